#!/usr/bin/env bash
# Makes sure the one build tool lunarlab needs beyond Rust and gcc is there:
# `cmake`, which the `wrapped2d` crate uses to build Box2D 2.3.
#
# Tries, in order: a cmake already on PATH; Debian's package (apt, as root);
# PyPI's `cmake` wheel (pip), linked into cargo's bin folder so that cargo's
# build scripts find it. PyPI's cmake 4.x needs CMAKE_POLICY_VERSION_MINIMUM,
# which .cargo/config.toml sets for every build.
set -euo pipefail

if command -v cmake >/dev/null 2>&1; then
  exit 0
fi

if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing cmake from Debian's packages" >&2
  if DEBIAN_FRONTEND=noninteractive apt-get install -y -q cmake >/dev/null 2>&1 ||
     { apt-get update -q >/dev/null 2>&1 &&
       DEBIAN_FRONTEND=noninteractive apt-get install -y -q cmake >/dev/null 2>&1; }; then
    command -v cmake >/dev/null 2>&1 && exit 0
  fi
  echo "setup: apt could not install cmake; trying PyPI" >&2
fi

echo "setup: installing cmake from PyPI" >&2
python3 -m pip install --quiet --user cmake 2>/dev/null || python3 -m pip install --quiet cmake
for dir in "$(python3 -m site --user-base)/bin" "$(python3 -c 'import sysconfig; print(sysconfig.get_path("scripts"))')"; do
  if [ -x "$dir/cmake" ]; then
    bin="${CARGO_HOME:-$HOME/.cargo}/bin"
    mkdir -p "$bin"
    ln -sf "$dir/cmake" "$bin/cmake"
    echo "setup: linked $dir/cmake into $bin" >&2
    exit 0
  fi
done
echo "setup: could not install cmake; install it (apt install cmake, or pip install cmake) and retry" >&2
exit 1
