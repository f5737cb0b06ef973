#!/bin/sh
# Installs crawl6's Debian build and test dependencies when missing; silent when all are present.
set -eu

HOST_PKGS="make cmake ninja-build g++ pkg-config dpkg-dev libeigen3-dev libgpiod-dev libi2c-dev libcmocka-dev \
libmujoco-dev nlohmann-json3-dev libcli11-dev libtomlplusplus-dev libsystemd-dev \
crossbuild-essential-armhf qemu-user gnuplot-nox systemd file libegl-dev libegl-mesa0 zlib1g-dev \
lintian ffmpeg valgrind libglfw3-dev xvfb xauth clang libclang-rt-14-dev \
libopenmpi-dev openmpi-bin libnlopt-cxx-dev"
ARMHF_PKGS="libgpiod-dev:armhf libi2c-dev:armhf libcmocka-dev:armhf libsystemd-dev:armhf \
libtomlplusplus-dev:armhf"

missing=""
for p in $HOST_PKGS $ARMHF_PKGS; do
  st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  case "$st" in
    *"install ok installed"*) ;;
    *) missing="$missing $p" ;;
  esac
done
need_arch=0
dpkg --print-foreign-architectures | grep -qx armhf || need_arch=1

[ -z "$missing" ] && [ "$need_arch" = 0 ] && exit 0

SUDO=""
if [ "$(id -u)" != 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO=sudo; else
    echo "install-deps: missing Debian packages:$missing" >&2
    echo "install-deps: run as root (or install sudo) so they can be installed" >&2
    exit 1
  fi
fi

echo "install-deps: installing:$missing"
[ "$need_arch" = 1 ] && $SUDO dpkg --add-architecture armhf
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
echo "install-deps: done"
