#!/bin/sh
# make deploy without a robot: fake ssh/scp record each command and run the remote side against a
# throwaway root (the package really installs there, maintainer scripts included; systemctl and
# the remote dpkg --print-architecture are recorders). Checks the happy path through `make deploy`
# as the README writes it (in a copy of the source tree: use_source_copy in common.sh) and that each failing step (no HOST, unreachable host, wrong architecture, copy, install,
# restart) stops with a clear message, a non-zero exit and no restart.
# usage: test_deploy.sh SOURCE_DIR ARMHF_BUILD_DIR
set -eu
src=$1
build=$2
. "$src/tests/packaging/common.sh"
use_source_copy
version=$(make_version)
deb="$tree/build/deb/crawl6_${version}_armhf.deb"

# --- fakes. FAKE_* (exported per case) steer them; every call is appended to $FAKE_LOG.
bin="$work/bin"
remote_bin="$work/remote-bin"
mkdir -p "$bin" "$remote_bin"
cat > "$bin/ssh" <<'EOF'
#!/bin/sh
# fake ssh [-t] HOST COMMAND...: the remote shell runs here with remote-bin first on PATH.
[ "$1" = -t ] && shift
host=$1
shift
echo "ssh $host $*" >> "$FAKE_LOG"
if [ "$host" != "$FAKE_HOST" ]; then
  echo "ssh: Could not resolve hostname ${host#*@}: Name or service not known" >&2
  exit 255
fi
PATH="$FAKE_REMOTE_BIN:$PATH" exec sh -c "$*"
EOF
cat > "$bin/scp" <<'EOF'
#!/bin/sh
# fake scp FILE HOST:PATH: copies into the throwaway root.
echo "scp $*" >> "$FAKE_LOG"
host=${2%%:*}
path=${2#*:}
if [ "$host" != "$FAKE_HOST" ] || [ -n "${FAKE_SCP_FAIL:-}" ]; then
  echo "scp: $path: No space left on device" >&2
  exit 1
fi
cp "$1" "$FAKE_ROOT$path"
EOF
cat > "$remote_bin/sudo" <<'EOF'
#!/bin/sh
echo "sudo $*" >> "$FAKE_LOG"
exec "$@"
EOF
cat > "$remote_bin/dpkg" <<'EOF'
#!/bin/sh
# The robot's dpkg: its architecture, or the real dpkg on the throwaway root.
if [ "$1" = --print-architecture ]; then echo "$FAKE_ARCH"; exit 0; fi
. "$FAKE_SRC/tests/packaging/common.sh"
dpkg_root "$FAKE_ROOT" "$@"
EOF
cat > "$remote_bin/apt-get" <<'EOF'
#!/bin/sh
# apt-get install -y --reinstall [--allow-downgrades] [-o Dpkg::Options::=OPT]... /PATH.deb: dpkg
# [OPT]... -i of that file in the throwaway root (stdin is not a terminal: a conffile prompt would
# fail the install). Like apt -y, refuses a lower version than the installed one unless allowed.
echo "apt-get $*" >> "$FAKE_LOG"
[ "$1 $2 $3" = "install -y --reinstall" ] || { echo "fake apt-get: unexpected arguments: $*" >&2; exit 100; }
shift 3
downgrade=no
[ "$1" = --allow-downgrades ] && { downgrade=yes; shift; }
opts=
while [ "$1" = -o ]; do
  case $2 in Dpkg::Options::=*) opts="$opts ${2#Dpkg::Options::=}" ;; *) echo "fake apt-get: -o $2" >&2; exit 100 ;; esac
  shift 2
done
if [ -n "${FAKE_APT_FAIL:-}" ]; then
  echo "E: Sub-process /usr/bin/dpkg returned an error code (1)" >&2
  exit 100
fi
installed=$(dpkg-query --admindir="$FAKE_ROOT/var/lib/dpkg" -W -f='${Version}' crawl6 2>/dev/null || true)
if [ -n "$installed" ] && [ $downgrade = no ] &&
   dpkg --compare-versions "$(dpkg-deb -f "$FAKE_ROOT$1" Version)" lt "$installed"; then
  echo "E: Packages were downgraded and -y was used without --allow-downgrades." >&2
  exit 100
fi
dpkg $opts -i "$FAKE_ROOT$1"
EOF
cat > "$remote_bin/systemctl" <<'EOF'
#!/bin/sh
echo "systemctl $*" >> "$FAKE_LOG"
case "$*" in
  "restart crawl6.service")
    [ -z "${FAKE_RESTART_FAIL:-}" ] || { echo "Job for crawl6.service failed." >&2; exit 1; } ;;
  "--no-pager status crawl6.service")
    if grep -q '^systemctl restart' "$FAKE_LOG"; then echo "* crawl6.service - active (running)"; else exit 3; fi ;;
  *) echo "fake systemctl: unexpected: $*" >&2; exit 1 ;;
esac
EOF
chmod +x "$bin"/* "$remote_bin"/*
export FAKE_REMOTE_BIN="$remote_bin" FAKE_SRC="$src" FAKE_HOST=debian@bbb FAKE_ARCH=armhf

# new_case NAME: fresh root and log, default knobs.
new_case() {
  case_dir="$work/case-$1"
  export FAKE_ROOT="$case_dir/root" FAKE_LOG="$case_dir/log"
  new_root "$FAKE_ROOT"
  : > "$FAKE_LOG"
  unset FAKE_SCP_FAIL FAKE_APT_FAIL FAKE_RESTART_FAIL
  FAKE_ARCH=armhf
}
deploy() { SSH="$bin/ssh" SCP="$bin/scp" sh "$src/tools/deb/deploy.sh" "$@" >"$case_dir/out" 2>"$case_dir/err" < /dev/null; }
# expect_failure WHAT MESSAGE: deploy failed (exit 1), said MESSAGE, and restarted nothing.
expect_failure() {
  [ "$status" -eq 1 ] || fail "$1: exit $status, expected 1"
  grep -q "$2" "$case_dir/err" || { cat "$case_dir/err" >&2; fail "$1: no message '$2'"; }
  ! grep -q '^systemctl restart' "$FAKE_LOG" || fail "$1: the service was restarted"
  [ ! -e "$FAKE_ROOT/usr/sbin/crawl6d" ] || fail "$1: the package got installed"
}

# Happy path: make deploy, which builds the package (make deb) first.
new_case ok
(cd "$tree" && make deploy HOST=$FAKE_HOST SSH="$bin/ssh" SCP="$bin/scp") \
  > "$case_dir/out" 2> "$case_dir/err" < /dev/null || { status=$?; cat "$case_dir/err" >&2; fail "make deploy exited $status"; }
[ -f "$deb" ] || fail "make deploy built no $deb"
remote=/tmp/crawl6_${version}_armhf.deb
cmp -s "$deb" "$FAKE_ROOT$remote" || fail "package not copied to $FAKE_HOST:$remote"
apt="apt-get install -y --reinstall --allow-downgrades -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold $remote"
expected="ssh $FAKE_HOST dpkg --print-architecture
scp build/deb/crawl6_${version}_armhf.deb $FAKE_HOST:$remote
ssh $FAKE_HOST sudo sh -c '$apt || exit 10; systemctl restart crawl6.service || exit 11'
sudo sh -c $apt || exit 10; systemctl restart crawl6.service || exit 11
$apt
systemctl restart crawl6.service
ssh $FAKE_HOST systemctl --no-pager status crawl6.service
systemctl --no-pager status crawl6.service"
[ "$(cat "$FAKE_LOG")" = "$expected" ] || { printf 'got:\n%s\n' "$(cat "$FAKE_LOG")" >&2; fail "deploy commands/order"; }
[ "$(dpkg-query --admindir="$FAKE_ROOT/var/lib/dpkg" -W -f='${Status} ${Version}' crawl6)" = \
  "install ok installed $version" ] || fail "crawl6 $version not installed in the robot's root"
[ -x "$FAKE_ROOT/usr/sbin/crawl6d" ] && grep -q '^crawl6:' "$FAKE_ROOT/etc/passwd" ||
  fail "install did not lay out crawl6d and its user"
for msg in "checking $FAKE_HOST" "copying crawl6_${version}_armhf.deb" "installing it on $FAKE_HOST" \
           "crawl6 $version runs on $FAKE_HOST"; do
  grep -q "deploy: $msg" "$case_dir/out" || fail "deploy did not print '$msg'"
done

# An upgrade whose default config changed keeps the robot's edited config, without a prompt.
conf="$FAKE_ROOT/etc/crawl6/crawl6d.toml"
echo "# edited on the robot" >> "$conf"
edited=$(cat "$conf")
repack="$work/repack"
dpkg-deb -R "$deb" "$repack"
echo "# new default" >> "$repack/etc/crawl6/crawl6d.toml"
sed -i "s/^Version: .*/Version: $version.1/" "$repack/DEBIAN/control"
(cd "$repack" && md5sum etc/crawl6/crawl6d.toml > md5.new && grep -v ' etc/crawl6/crawl6d.toml$' DEBIAN/md5sums >> md5.new &&
  LC_ALL=C sort -k2 md5.new > DEBIAN/md5sums && rm md5.new)
upgrade="$tree/build/deb/crawl6_$version.1_armhf.deb"
dpkg-deb --root-owner-group -b "$repack" "$upgrade" >/dev/null
: > "$FAKE_LOG"
deploy $FAKE_HOST "$upgrade" || { cat "$case_dir/err" >&2; fail "upgrade with an edited config failed"; }
[ "$(cat "$conf")" = "$edited" ] || fail "upgrade replaced the robot's edited crawl6d.toml"
grep -q '^# new default$' "$conf.dpkg-dist" || fail "upgrade did not leave the new default as crawl6d.toml.dpkg-dist"
grep -q 'Keeping old config file' "$case_dir/out" "$case_dir/err" || fail "upgrade did not say it kept the config"
grep -q '^systemctl restart' "$FAKE_LOG" || fail "upgrade did not restart"
# Going back to the older build (bisecting on the robot) installs it too.
deploy $FAKE_HOST "$deb" || { cat "$case_dir/err" >&2; fail "deploying an older version failed"; }
[ "$(dpkg-query --admindir="$FAKE_ROOT/var/lib/dpkg" -W -f='${Version}' crawl6)" = $version ] ||
  fail "older version not installed"

# make deploy without HOST= must not fall back to the Makefile's HOST (the host build directory).
new_case nohost
status=0
make -s -C "$tree" -o deb deploy SSH="$bin/ssh" SCP="$bin/scp" \
  > "$case_dir/out" 2> "$case_dir/err" < /dev/null || status=$?
[ "$status" -ne 0 ] && grep -q 'deploy: set HOST' "$case_dir/err" || fail "make deploy without HOST: exit $status"
[ ! -s "$FAKE_LOG" ] || fail "make deploy without HOST ran: $(cat "$FAKE_LOG")"

new_case unreachable
status=0; deploy nobody@nowhere "$deb" || status=$?
expect_failure unreachable "cannot run commands on nobody@nowhere over ssh (exit 255)"
! grep -q '^scp' "$FAKE_LOG" || fail "unreachable: copied anyway"

new_case arch
FAKE_ARCH=arm64
status=0; deploy $FAKE_HOST "$deb" || status=$?
expect_failure arch "reports architecture 'arm64'; the package is for armhf"
! grep -q '^scp' "$FAKE_LOG" || fail "arch: copied to a non-armhf host"

new_case copy
export FAKE_SCP_FAIL=1
status=0; deploy $FAKE_HOST "$deb" || status=$?
expect_failure copy "copying .* failed (exit 1); nothing was installed"
! grep -q '^apt-get' "$FAKE_LOG" || fail "copy: installed after a failed copy"

new_case install
export FAKE_APT_FAIL=1
status=0; deploy $FAKE_HOST "$deb" || status=$?
expect_failure install "installing $remote on $FAKE_HOST failed"
grep -q 'E: Sub-process' "$case_dir/err" || fail "install: apt-get's own message not shown"

new_case restart
export FAKE_RESTART_FAIL=1
status=0; deploy $FAKE_HOST "$deb" || status=$?
[ "$status" -eq 1 ] && grep -q "crawl6 did not start on $FAKE_HOST" "$case_dir/err" ||
  fail "restart failure: exit $status, $(cat "$case_dir/err")"
! grep -q 'status crawl6' "$FAKE_LOG" || fail "restart: reported status after a failed restart"

new_case usage
status=0; deploy $FAKE_HOST "$work/missing.deb" || status=$?
[ "$status" -eq 2 ] && grep -q "missing.deb does not exist" "$case_dir/err" || fail "missing package: exit $status"
[ ! -s "$FAKE_LOG" ] || fail "missing package: contacted the host"
echo "deploy: copy, install, restart and every failure path ok"
