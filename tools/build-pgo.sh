#!/usr/bin/env bash
# Builds lunarlab's release binary (and the env's throughput example) with
# Box2D optimised by gcc's profile-guided optimisation, into target/pgo:
#
#   bash tools/build-pgo.sh          # prints the binary's path
#
# 1. Box2D built instrumented (-fprofile-generate) and the throughput example
#    run on it for 3 seconds: random-action episodes with resets, and the
#    vector env on one thread. That records the profile.
# 2. Box2D built again with -fprofile-use, and the binary linked.
# 3. `cargo test -p lunarlab-env` on that build: the recorded gymnasium
#    episodes, bit for bit. PGO changes no floating point: baseline x86-64 has
#    no FMA and nothing enables fast-math.
#
# It is opt-in, not the default build: gcc's profile files are bound to
# the gcc version and to the absolute paths of the objects they profile,
# and the wheel is built by zig's clang. bench/box2d_builds.py measures what
# it gains (docs/performance.md).
set -euo pipefail
cd "$(dirname "$0")/.."

target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$PWD/$target" ;; esac
export CARGO_TARGET_DIR="$target/pgo"
profile="$CARGO_TARGET_DIR/box2d-profile"
# libgcov linked in both steps keeps rustc's flags, and so Box2D's build
# folder and the names of the profile files, the same in both.
export RUSTFLAGS="-Clink-arg=-fprofile-generate"

rm -rf "$profile"
echo "build-pgo: Box2D instrumented" >&2
CXXFLAGS="-fprofile-generate=$profile -fprofile-update=single" \
  cargo build --release -q -p lunarlab-env --features profile --example throughput
"$CARGO_TARGET_DIR/release/examples/throughput" --seconds 3 --threads 1 >/dev/null
rm "$CARGO_TARGET_DIR/release/examples/throughput"

echo "build-pgo: Box2D with the profile" >&2
export CXXFLAGS="-fprofile-use=$profile -fprofile-partial-training -Wno-missing-profile"
cargo build --release -q -p lunarlab-env --features profile --example throughput
cargo build --release -q -p lunarlab-cli
echo "build-pgo: the recorded gymnasium episodes on this build" >&2
cargo test --release -q -p lunarlab-env >&2
echo "$CARGO_TARGET_DIR/release/lunarlab"
