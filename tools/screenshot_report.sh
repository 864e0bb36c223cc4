#!/usr/bin/env bash
# Opens a reproduction report in a real browser (headless Chromium) and saves
# a screenshot of the whole page, to check by eye that every table is filled
# and every picture loads.
#
#   bash tools/screenshot_report.sh [REPORT_DIR] [OUT.png] [HEIGHT]
#
# Installs Debian's `chromium` package with apt if no Chromium is on PATH
# (needs root). The page is rendered in a window 1280 px wide and HEIGHT px
# tall (default 16000, which holds a whole report; the rest stays white).
set -euo pipefail

report="${1:-report}"
out="${2:-$report/screenshot.png}"
height="${3:-16000}"
page="$(cd "$report" && pwd)/index.html"
[ -f "$page" ] || { echo "screenshot: $page does not exist; run lunarlab reproduce first" >&2; exit 1; }

browser="$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)"
if [ -z "$browser" ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "screenshot: installing chromium from Debian's packages" >&2
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1 ||
      { apt-get update -q >/dev/null 2>&1 &&
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends chromium >/dev/null 2>&1; }
    browser="$(command -v chromium)"
  else
    echo "screenshot: no Chromium on PATH; install Debian's chromium package" >&2
    exit 1
  fi
fi

flags=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --hide-scrollbars)
"$browser" "${flags[@]}" --window-size="1280,$height" --screenshot="$out" "file://$page" >/dev/null 2>&1
echo "screenshot: wrote $out (1280x$height)" >&2
