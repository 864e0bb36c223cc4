#!/usr/bin/env bash
# The release wheel for users: dist/lunarlab-<version>-cp39-abi3-manylinux_2_17_x86_64.whl,
# one file for every CPython from 3.9 on (abi3), for x86-64 Linux with glibc
# 2.17 or newer (manylinux2014), installable without Rust or a C compiler.
#
# maturin builds it with Cargo.toml's `wheel` profile; `--zig` links it with
# zig (PyPI's ziglang) against glibc 2.17's symbols and compiles Box2D's C++
# (the wrapped2d crate's cmake build, through zig's cc/c++ and cmake
# toolchain file) for the same target, with libc++ linked in statically.
# Nothing sets -C target-cpu or -march: the code is baseline x86-64 (SSE2),
# and the AVX2/AVX-512 kernels are chosen at run time.
#
# Checks, after the build: `auditwheel show` (the policy, no library outside
# it) and tools/check_wheel_isa.py (no instruction beyond baseline x86-64
# outside the run-time dispatched kernels). The check needs function names,
# which the shipped library has not: the same build is linked twice, once with
# its symbols (for the check) and once stripped (the wheel), and the check
# asserts both have the same code.
#
# Tools (tools/requirements-wheel.txt) go to $LUNARLAB_BUILD_VENV, default
# .venv-build; the build to $CARGO_TARGET_DIR, default target/.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS

for var in RUSTFLAGS CARGO_ENCODED_RUSTFLAGS CARGO_BUILD_RUSTFLAGS CFLAGS CXXFLAGS; do
  if [[ "${!var:-}" =~ target-cpu|target-feature|-march|-mavx ]]; then
    echo "build-wheel: $var=${!var} would tie the wheel to one CPU; unset it" >&2
    exit 1
  fi
done

bash tools/setup.sh  # cmake, which the wrapped2d crate runs to build Box2D
venv="${LUNARLAB_BUILD_VENV:-.venv-build}"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet -r tools/requirements-wheel.txt
export PATH="$PWD/$venv/bin:$PATH"

target="${CARGO_TARGET_DIR:-$PWD/target}"
check="$target/wheel-check"
rm -rf "$check"
mkdir -p "$check" dist
rm -f dist/lunarlab-*.whl

# Both builds keep every crate's symbols (the profile strips none) so that
# they share the compiled crates; only the last link differs.
export CARGO_PROFILE_WHEEL_STRIP=none
build=(maturin build --quiet --profile wheel --zig --compatibility manylinux2014 --interpreter python3.9)
echo "build-wheel: building with symbols, for the instruction check" >&2
nice "${build[@]}" --strip false --out "$check/symbols"
echo "build-wheel: linking the stripped wheel" >&2
nice "${build[@]}" --strip true --out dist

wheel=$(ls dist/lunarlab-*.whl)
python3 - "$check/symbols"/lunarlab-*.whl "$wheel" "$check" <<'PY'
import sys, zipfile
from pathlib import Path
name = "lunarlab/_lunarlab.abi3.so"
for source, out in ((sys.argv[1], "symbols.so"), (sys.argv[2], "shipped.so")):
    Path(sys.argv[3], out).write_bytes(zipfile.ZipFile(source).read(name))
PY
auditwheel show "$wheel"
python3 tools/check_wheel_isa.py "$check/symbols.so" --stripped "$check/shipped.so"
ls -l "$wheel"
echo "build-wheel: $wheel in $((SECONDS - start)) s; install it with: pip install $wheel" >&2
