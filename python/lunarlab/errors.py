"""The exceptions lunarlab raises, each also the exception gymnasium's own
Lunar Lander would raise for the same mistake, so existing ``except`` clauses
keep working."""

from __future__ import annotations

import gymnasium


class InvalidAction(gymnasium.error.InvalidAction, ValueError, AssertionError):
    """An action outside the action space: wrong type or shape, out of range,
    NaN or infinite. Gymnasium's Lunar Lander asserts on a bad discrete
    action, hence ``AssertionError`` too."""


class InvalidConfig(ValueError, AssertionError):
    """A constructor argument gymnasium refuses (gravity outside (-12, 0),
    which it asserts) or one that would give NaN observations; or a training
    preset, configuration key, value or seed lunarlab refuses (nothing is
    written then)."""


class InvalidDemos(InvalidConfig):
    """A demonstrations file (``[guide] demos``) lunarlab refuses: missing or
    unreadable, of another format or environment, misshapen, with an
    observation that differs from lunarlab's replay before the first leg
    contact, with fewer episodes than ``guide.demo_episodes``, or changed
    since the run began. Nothing is written then."""


class MissingDependency(ImportError):
    """An optional package a call needs is not installed (h5py to read a
    Minari dataset, minari to write one); the message names the package and
    the ``pip install`` that adds it. Nothing is written then."""
