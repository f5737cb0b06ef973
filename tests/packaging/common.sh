# shellcheck shell=sh
# Sourced by the packaging tests: a scratch directory $work (removed at exit), fail(), and an
# empty Debian root that dpkg installs into as if it were the robot (maintainer scripts run
# chrootless, with DPKG_ROOT set, on the host's tools).
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# new_root DIR: create it; dpkg_root DIR ARGS...: run dpkg on it.
new_root() {
  mkdir -p "$1/etc" "$1/var/lib/dpkg/info" "$1/var/lib/dpkg/updates" "$1/usr/sbin" "$1/tmp"
  : > "$1/var/lib/dpkg/status"
  printf 'root:x:0:0:root:/root:/bin/sh\n' > "$1/etc/passwd"
  printf 'root:x:0:\n' > "$1/etc/group"
}
dpkg_root() {
  r=$1
  shift
  /usr/bin/dpkg --root="$r" --force-script-chrootless --force-depends --force-architecture \
    --force-not-root --log=/dev/null "$@"
}
