#!/usr/bin/env bash
# Makes sure what lunarlab needs beyond Rust, gcc and Python is there:
# `cmake`, which the `wrapped2d` crate uses to build Box2D 2.3, and a
# TrueType font for the text in plots (Debian's fonts-dejavu-core).
#
# Tries, in order: a cmake already on PATH; Debian's package (apt, as root);
# PyPI's `cmake` wheel (pip), linked into cargo's bin folder so that cargo's
# build scripts find it. PyPI's cmake 4.x needs CMAKE_POLICY_VERSION_MINIMUM,
# which .cargo/config.toml sets for every build.
set -euo pipefail

# The font is optional at build time: only plots need it, and they say so.
if [ ! -f /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf ] && [ -z "${LUNARLAB_FONT:-}" ] &&
   [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "setup: installing fonts-dejavu-core for plot labels" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q fonts-dejavu-core >/dev/null 2>&1 ||
    echo "setup: could not install fonts-dejavu-core; plots will ask for LUNARLAB_FONT" >&2
fi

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
