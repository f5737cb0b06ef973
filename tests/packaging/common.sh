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

# The Makefile's targets as the README writes them (`make deb`, `make deploy HOST=...`: default
# BUILD=build, a path relative to the source tree) on the cross build under test. use_source_copy
# sets $tree, a copy of the source tree's files (git's files as they are in the work tree, no
# build output) whose build/armhf links to $build, and exports GIT_DIR so make's VERSION and the
# package's commit are the checkout's. Why a copy: in the checkout itself `make deb` would write
# its own build/deb (the developer's package, raced by the other packaging test), and where its
# build/armhf is not the build under test it would cross-build everything again (~10 min on 2
# cores). A relative BUILD from the checkout to $work would not do: it climbs to / and so resolves
# from any directory, which hid build-deb.sh giving dpkg-shlibdeps a path relative to the directory
# it had left. In the copy the same recipe runs with the same relative paths, prerequisites
# included (deps; cross: a no-op ninja run on the built tree). Outer make flags must not leak in.
unset MAKEFLAGS MFLAGS MAKELEVEL
use_source_copy() {
  tree="$work/src"
  mkdir -p "$tree"
  if git -C "$src" rev-parse --git-dir >/dev/null 2>&1; then
    (cd "$src" && git ls-files -z -co --exclude-standard |
      xargs -0 sh -c 'for f; do [ -e "$f" ] && printf "%s\0" "$f"; done' sh | tar --null -T - -cf -) | tar -C "$tree" -xf -
    GIT_DIR=$(git -C "$src" rev-parse --absolute-git-dir)
    export GIT_DIR
  else
    tar -C "$src" --exclude=./build --exclude=./.git -cf - . | tar -C "$tree" -xf -
  fi
  mkdir -p "$tree/build"
  ln -s "$(cd "$build" && pwd)" "$tree/build/armhf"
  # make would reconfigure the build from the copy (and CMake refuse it): say what to do instead.
  for f in CMakeLists.txt toolchain.cmake; do
    [ "$tree/$f" -nt "$build/build.ninja" ] && fail "$f is newer than $build/build.ninja: build $build first"
  done
  return 0
}
# The version make deb gives this checkout (README: 0.1.0+git<commits>.<hash>).
make_version() {
  echo "0.1.0+git$(git -C "$src" rev-list --count HEAD 2>/dev/null || echo 0).$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo unknown)"
}
