#!/bin/sh
# Builds the crawl6 armhf Debian package from a cross build's install tree with dpkg-deb.
# usage: build-deb.sh BUILD_DIR OUT_DIR VERSION
# Writes OUT_DIR/crawl6_VERSION_armhf.deb (path printed on stdout) and the binaries' debug symbols
# in OUT_DIR/debug/ (not packaged; gdb finds them through the binaries' .gnu_debuglink).
# SOURCE_DATE_EPOCH (default: the last commit's time) dates the changelog, the man pages and every
# file, so the same binaries give the same package bytes (tests/packaging/test_deb.sh checks).
set -eu
build=$1
out=$2
version=$3
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
triple=arm-linux-gnueabihf
maintainer=${DEB_MAINTAINER:-"crawl6 maintainers <maintainers@users.noreply.crawl6.example>"}
# Outside a git checkout: now (lintian rejects files dated before 1975).
SOURCE_DATE_EPOCH=${SOURCE_DATE_EPOCH:-$(git -C "$src" log -1 --format=%ct 2>/dev/null || date +%s)}
export SOURCE_DATE_EPOCH

mkdir -p "$out"
# Absolute: dpkg-shlibdeps runs in a scratch directory, where a relative OUT_DIR (make's default
# BUILD=build) would name nothing.
stage="$(cd "$out" && pwd)/stage"
rm -rf "$stage" "$out/debug"
mkdir -p "$stage" "$out/debug"
DESTDIR="$stage" cmake --install "$build" --prefix /usr >/dev/null

for f in usr/sbin/crawl6d usr/bin/crawl6ctl lib/systemd/system/crawl6.service etc/crawl6/crawl6d.toml; do
  if [ ! -e "$stage/$f" ]; then
    echo "build-deb: $f is missing from the install tree of $build (was it built?)" >&2
    exit 1
  fi
done
for f in "$stage"/usr/sbin/crawl6d "$stage"/usr/bin/crawl6ctl; do
  if ! file -b "$f" | grep -q 'ELF 32-bit LSB.*ARM'; then
    echo "build-deb: $f is not an armhf binary: $(file -b "$f")" >&2
    exit 1
  fi
  # Debian policy 10.1: installed binaries are stripped; the symbols stay next to the package.
  dbg="$out/debug/$(basename "$f").debug"
  $triple-objcopy --only-keep-debug "$f" "$dbg"
  $triple-strip --strip-unneeded --remove-section=.comment --remove-section=.note "$f"
  $triple-objcopy --add-gnu-debuglink="$dbg" "$f"
done

# Man pages are the binaries' own --help texts (qemu-arm runs the armhf builds here).
date=$(date -u -d "@$SOURCE_DATE_EPOCH" +%Y-%m-%d)
qemu="qemu-arm -L /usr/$triple"
man="$stage/usr/share/man"
mkdir -p "$man/man8" "$man/man1"
sh "$here/help-to-man.sh" crawl6d 8 "$version" "$date" \
  "crawl6ctl(1), crawl6.service in /lib/systemd/system, /etc/crawl6/crawl6d.toml, /usr/share/doc/crawl6/README.md" \
  "$qemu -0 crawl6d" "$stage/usr/sbin/crawl6d" > "$man/man8/crawl6d.8"
sh "$here/help-to-man.sh" crawl6ctl 1 "$version" "$date" \
  "crawl6d(8), /usr/share/doc/crawl6/README.md" \
  "$qemu -0 crawl6ctl" "$stage/usr/bin/crawl6ctl" > "$man/man1/crawl6ctl.1"
gzip -9n "$man/man8/crawl6d.8" "$man/man1/crawl6ctl.1"

doc="$stage/usr/share/doc/crawl6"
install -D -m 0644 "$here/copyright" "$doc/copyright"
# crawl6.service's Documentation= points at the README; it stays uncompressed so that link works.
install -m 0644 "$src/README.md" "$doc/README.md"
[ -f "$src/docs/calibration.md" ] && install -m 0644 "$src/docs/calibration.md" "$doc/calibration.md"
commit=$(git -C "$src" rev-parse --short HEAD 2>/dev/null || echo unknown)
# Policy 12.7: a native version (no Debian revision after a hyphen) has changelog.gz, else changelog.Debian.gz.
case $version in *-*) changelog="$doc/changelog.Debian" ;; *) changelog="$doc/changelog" ;; esac
cat > "$changelog" <<CHANGELOG
crawl6 ($version) unstable; urgency=medium

  * Package built from crawl6 git commit $commit; the repository history
    (git log) is the change log.

 -- $maintainer  $(date -u -R -d "@$SOURCE_DATE_EPOCH")
CHANGELOG
gzip -9n "$changelog"
install -D -m 0644 "$here/lintian-overrides" "$stage/usr/share/lintian/overrides/crawl6"
install -D -m 0644 "$here/sysusers-crawl6.conf" "$stage/usr/lib/sysusers.d/crawl6.conf"
install -D -m 0644 "$here/60-crawl6.rules" "$stage/lib/udev/rules.d/60-crawl6.rules"

# Depends: the shared libraries the binaries link (readelf -d NEEDED) mapped to packages and minimum
# versions by dpkg-shlibdeps from the installed armhf libraries' symbols files; systemd provides
# systemd-sysusers (postinst) and runs the unit.
shlib=$(mktemp -d)
trap 'rm -rf "$shlib"' EXIT
mkdir -p "$shlib/debian"
printf 'Source: crawl6\n\nPackage: crawl6\nArchitecture: armhf\n' > "$shlib/debian/control"
shlibs=$(cd "$shlib" && DEB_HOST_ARCH=armhf DEB_HOST_MULTIARCH=$triple \
  dpkg-shlibdeps -O -e"$stage/usr/sbin/crawl6d" -e"$stage/usr/bin/crawl6ctl" 2>"$shlib/log") || {
  cat "$shlib/log" >&2
  echo "build-deb: dpkg-shlibdeps could not map the binaries' libraries to armhf packages" >&2
  exit 1
}
depends="${shlibs#shlibs:Depends=}, systemd"

mkdir -p "$stage/DEBIAN"
for s in postinst prerm postrm; do install -m 0755 "$here/$s" "$stage/DEBIAN/$s"; done
find "$stage/etc" -type f | sed "s|^$stage||" | sort > "$stage/DEBIAN/conffiles"
(cd "$stage" && find . -path ./DEBIAN -prune -o -type f -print | sed 's|^\./||' | LC_ALL=C sort |
  xargs md5sum) > "$stage/DEBIAN/md5sums"
size_kb=$(du -sk --exclude=DEBIAN "$stage" | cut -f1)
cat > "$stage/DEBIAN/control" <<CONTROL
Package: crawl6
Version: $version
Architecture: armhf
Maintainer: $maintainer
Installed-Size: $size_kb
Depends: $depends
Section: misc
Priority: optional
Description: gait daemon and control tool for the crawl6 quadruped robot
 crawl6d plays compiled-in crawling gaits at 50 Hz on a BeagleBone Black
 through a PCA9685 servo board on /dev/i2c-2; crawl6ctl jogs, calibrates and
 commands it over the daemon's control socket.
CONTROL
# Every file dated SOURCE_DATE_EPOCH (dpkg-deb itself only clamps newer ones): neither checkout
# nor build times reach the package.
find "$stage" -exec touch -h -d "@$SOURCE_DATE_EPOCH" {} +
deb="$out/crawl6_${version}_armhf.deb"
dpkg-deb --root-owner-group -Zxz --build "$stage" "$deb" >/dev/null
echo "$deb"
