#!/bin/sh
# Builds the armhf package with `make deb` in a copy of the source tree (use_source_copy in common.sh),
# inspects it (dpkg-deb, lintian), and installs, removes and purges it in a throwaway root so the
# maintainer scripts run for real (user, groups, state dir, unit enable state, conffiles).
# usage: test_deb.sh SOURCE_DIR ARMHF_BUILD_DIR
set -eu
src=$1
build=$2
. "$src/tests/packaging/common.sh"

export SOURCE_DATE_EPOCH=1765000000
use_source_copy
version=$(make_version)
(cd "$tree" && make deb) > "$work/make.out" 2>&1 || { cat "$work/make.out" >&2; fail "make deb failed"; }
cat "$work/make.out"
# README: the package is build/deb/crawl6_0.1.0+git<commits>.<hash>_armhf.deb, its path printed.
[ "$(tail -n 1 "$work/make.out")" = "build/deb/crawl6_${version}_armhf.deb" ] ||
  fail "make deb did not print build/deb/crawl6_${version}_armhf.deb"
deb="$tree/build/deb/crawl6_${version}_armhf.deb"
[ -f "$deb" ] || fail "no package at $deb"
# Reproducible: a second build from the same binaries (a moment later) gives the same bytes.
again=$(sh "$src/tools/deb/build-deb.sh" "$build" "$work/again" "$version")
cmp -s "$deb" "$again" || fail "two builds from the same binaries differ: $deb $again"
# A version with a Debian revision has changelog.Debian.gz (policy 12.7), a native one changelog.gz.
revision=$(sh "$src/tools/deb/build-deb.sh" "$build" "$work/revision" 0.0.0-test)
[ "$(basename "$revision")" = crawl6_0.0.0-test_armhf.deb ] || fail "package file name $(basename "$revision")"
dpkg-deb -f "$revision" Version | grep -qx 0.0.0-test || fail "version of $revision"
dpkg-deb -c "$revision" | grep -q ' ./usr/share/doc/crawl6/changelog.Debian.gz$' || fail "0.0.0-test: no changelog.Debian.gz"

info=$(dpkg-deb -I "$deb")
echo "$info" | grep -q '^ Package: crawl6$' || fail "package name"
echo "$info" | grep -qxF " Version: $version" || fail "version"
echo "$info" | grep -q '^ Architecture: armhf$' || fail "architecture"
for s in postinst prerm postrm conffiles md5sums; do echo "$info" | grep -q " $s" || fail "control member $s missing"; done
# Depends must name the package of every library the binaries link (readelf -d NEEDED).
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
stage="$tree/build/deb/stage"
for lib in $(for b in "$stage/usr/sbin/crawl6d" "$stage/usr/bin/crawl6ctl"; do readelf -d "$b"; done |
             sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | sort -u); do
  case $lib in
    libc.so.6|libm.so.6|ld-linux-armhf.so.3) pkg=libc6 ;;  # ld.so: -fstack-protector's guard lives there on ARM
    libstdc++.so.6) pkg=libstdc++6 ;;
    libgcc_s.so.1) pkg=libgcc-s1 ;;
    libgpiod.so.2) pkg=libgpiod2 ;;
    libsystemd.so.0) pkg=libsystemd0 ;;
    *) fail "binaries link $lib, which this test does not know: add its package here and check Depends" ;;
  esac
  case ", $depends," in *", $pkg "*|*", $pkg,"*) ;; *) fail "Depends lacks $pkg (for $lib): $depends" ;; esac
done
case ", $depends," in *", systemd,"*) ;; *) fail "Depends lacks systemd (systemd-sysusers in postinst)" ;; esac

contents=$(dpkg-deb -c "$deb")
for f in ./usr/sbin/crawl6d ./usr/bin/crawl6ctl ./lib/systemd/system/crawl6.service \
         ./etc/crawl6/crawl6d.toml ./usr/lib/sysusers.d/crawl6.conf ./lib/udev/rules.d/60-crawl6.rules \
         ./usr/share/doc/crawl6/copyright ./usr/share/doc/crawl6/changelog.gz ./usr/share/doc/crawl6/README.md \
         ./usr/share/man/man8/crawl6d.8.gz ./usr/share/man/man1/crawl6ctl.1.gz; do
  echo "$contents" | grep -q " $f\$" || fail "$f not in package"
done
echo "$contents" | grep -v ' root/root ' | grep -q . && fail "files not owned by root/root"
# The man pages are the binaries' --help texts, subcommands included.
zcat "$stage/usr/share/man/man1/crawl6ctl.1.gz" | grep -q '^\.SS calib zero$' || fail "crawl6ctl.1 lacks 'calib zero'"
zcat "$stage/usr/share/man/man8/crawl6d.8.gz" | grep -q 'check\\-config' || fail "crawl6d.8 lacks --check-config"

# lintian: no error or warning may remain; tools/deb/lintian-overrides says why each override is
# there. Info tags are printed (hardening-no-fortify-functions needs -D_FORTIFY_SOURCE in the build).
if ! lintian --fail-on error,warning --display-info --pedantic --no-cfg "$deb" > "$work/lintian" 2>&1; then
  cat "$work/lintian" >&2
  fail "lintian reports errors or warnings"
fi
grep -v 'root privileges' "$work/lintian" || true

root="$work/root"
new_root "$root"
dpkg_root "$root" -i "$deb" >/dev/null || fail "dpkg -i into throwaway root"
grep -q '^crawl6:' "$root/etc/passwd" || fail "postinst did not create user crawl6"
grep -q '^i2c:.*crawl6' "$root/etc/group" || fail "crawl6 not in group i2c"
grep -q '^gpio:.*crawl6' "$root/etc/group" || fail "crawl6 not in group gpio"
[ -d "$root/var/lib/crawl6" ] || fail "state dir /var/lib/crawl6 not created"
[ -x "$root/usr/sbin/crawl6d" ] || fail "crawl6d not installed"
wants="$root/etc/systemd/system/multi-user.target.wants/crawl6.service"
[ "$(readlink "$wants")" = /lib/systemd/system/crawl6.service ] || fail "postinst did not enable crawl6.service"
(cd "$root" && md5sum --quiet -c var/lib/dpkg/info/crawl6.md5sums) || fail "installed files differ from md5sums"

# An administrator's disable survives a reinstall (deb-systemd-helper's state, not a blind enable).
rm "$wants"
dpkg_root "$root" -i "$deb" >/dev/null || fail "reinstall"
[ ! -e "$wants" ] || fail "reinstall re-enabled a disabled crawl6.service"
ln -s /lib/systemd/system/crawl6.service "$wants"

echo "calibration" > "$root/var/lib/crawl6/calibration.toml"
dpkg_root "$root" -r crawl6 >/dev/null || fail "dpkg -r"
[ ! -e "$root/usr/sbin/crawl6d" ] || fail "crawl6d left after remove"
[ -f "$root/etc/crawl6/crawl6d.toml" ] || fail "conffile must survive remove"
dpkg_root "$root" -P crawl6 >/dev/null 2>&1 || fail "dpkg -P"
[ ! -e "$root/etc/crawl6/crawl6d.toml" ] || fail "conffile left after purge"
[ ! -L "$wants" ] || fail "enable link left after purge"
[ ! -e "$root/etc/systemd/system/crawl6.service" ] || fail "mask left after purge"
[ -f "$root/var/lib/crawl6/calibration.toml" ] || fail "purge must keep the calibration"
echo "deb package: contents, Depends, lintian, install, reinstall, remove and purge ok"
