#!/bin/sh
# Debian/Ubuntu system packages the README's set-up needs, installed only where missing.
#   sh tools/system-packages.sh render   headless OpenGL: Mesa's EGL and llvmpipe (ltsd render)
#   sh tools/system-packages.sh test     + a virtual X server for the viewer tests and a headless
#                                         Chromium (WebGL2 by SwiftShader) for the browser page's tests
# Runs apt-get as root, or through sudo; prints what it installs; does nothing when all are there.
set -eu
render="libegl1 libegl-mesa0 libgl1-mesa-dri"
case "${1:-}" in
  render) want="$render" ;;
  test) want="$render xvfb xauth libxtst6 chromium-headless-shell" ;;
  *) echo "usage: sh tools/system-packages.sh render|test" >&2; exit 2 ;;
esac
missing=""
for p in $want; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
if ! command -v apt-get >/dev/null 2>&1; then
  echo "missing system packages:$missing (no apt-get here: install them with your package manager)" >&2
  exit 1
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "installing system packages:$missing"
$sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >/dev/null
