#!/usr/bin/env bash
# The Python half of the test suite: builds one wheel of the `lunarlab`
# package (maturin, the dev profile), installs it into the virtualenv
# .venv-test beside gymnasium[box2d] from PyPI and runs pytest on
# python/tests, which compares lunarlab against gymnasium itself; then
# tools/test_wheel.py installs the same wheel into a fresh virtualenv on a
# PATH without cargo, rustc or gcc and runs it there.
#
# The tests that train an agent call the `lunarlab` binary: $LUNARLAB_BIN,
# else the debug build `cargo test --workspace` leaves in target/debug
# ($CARGO_TARGET_DIR/debug where that is set).
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${LUNARLAB_TEST_VENV:-.venv-test}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet -r tools/requirements-python-test.txt
target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$PWD/$target" ;; esac
# The dev profile, as `cargo test --workspace` builds it: the extension reuses
# that build, and Rust computes the same bits in every profile (it neither
# reassociates nor fuses floating point by itself). One wheel, built once,
# serves both installs below; the release wheel is tools/build-wheel.sh's.
wheels="$target/wheels-dev"
rm -f "$wheels"/lunarlab-*.whl
"$venv/bin/maturin" build --quiet --profile dev --interpreter "$venv/bin/python" --out "$wheels"
wheel=$(ls "$wheels"/lunarlab-*.whl)
"$venv/bin/python" -m pip uninstall --quiet --yes lunarlab 2>/dev/null || true
"$venv/bin/python" -m pip install --quiet "$wheel"
export LUNARLAB_BIN="${LUNARLAB_BIN:-$target/debug/lunarlab}"
if [ ! -x "$LUNARLAB_BIN" ]; then
  cargo build --quiet -p lunarlab-cli
fi
"$venv/bin/python" -m pytest -q python/tests "$@"
"$venv/bin/python" tools/test_wheel.py "$wheel"
