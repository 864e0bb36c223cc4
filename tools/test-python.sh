#!/usr/bin/env bash
# The Python half of the test suite: builds and installs the `lunarlab`
# package with `pip install .` (maturin, the dev profile) into the virtualenv
# .venv-test beside gymnasium[box2d] from PyPI, then runs pytest on
# python/tests, which compares lunarlab against gymnasium itself.
#
# The tests that train an agent call the `lunarlab` binary: $LUNARLAB_BIN,
# else the debug build `cargo test --workspace` leaves in target/debug.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${LUNARLAB_TEST_VENV:-.venv-test}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet -r tools/requirements-python-test.txt
# The dev profile, as `cargo test --workspace` builds it: the extension reuses
# that build, and Rust computes the same bits in every profile (it neither
# reassociates nor fuses floating point by itself).
"$venv/bin/python" -m pip install --quiet --config-settings=build-args="--profile dev" .
export LUNARLAB_BIN="${LUNARLAB_BIN:-$PWD/target/debug/lunarlab}"
if [ ! -x "$LUNARLAB_BIN" ]; then
  cargo build --quiet -p lunarlab-cli
fi
"$venv/bin/python" -m pytest -q python/tests "$@"
