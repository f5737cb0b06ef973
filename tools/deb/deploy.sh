#!/bin/sh
# Installs a crawl6 package on the robot over ssh (make deploy): check the host is armhf, copy the
# package, install it with apt (which resolves its Depends), restart crawl6 and show its state.
# usage: deploy.sh USER@HOST PACKAGE.deb
# SSH and SCP (default ssh, scp) are the commands used, e.g. SSH="ssh -p 2222" SCP="scp -P 2222".
# Exit status: 0 deployed and running; 1 a step failed (the message names it); 2 usage error.
# SSH and SCP are command lines: their expansions are split into words on purpose.
# shellcheck disable=SC2086
set -u
ssh_cmd=${SSH:-ssh}
scp_cmd=${SCP:-scp}

if [ $# -ne 2 ] || [ -z "$1" ]; then
  echo "usage: deploy.sh USER@HOST PACKAGE.deb (make deploy HOST=debian@beaglebone.local)" >&2
  exit 2
fi
host=$1
deb=$2
if [ ! -f "$deb" ]; then
  echo "deploy: package $deb does not exist (make deb builds it)" >&2
  exit 2
fi
remote="/tmp/$(basename "$deb")"
fail() { echo "deploy: $*" >&2; exit 1; }
# sudo on the robot may ask for a password: give it a terminal when we have one.
tty=
[ -t 0 ] && tty=-t

echo "deploy: checking $host"
arch=$($ssh_cmd "$host" dpkg --print-architecture)
status=$?
[ $status -eq 0 ] || fail "cannot run commands on $host over ssh (exit $status): check the host name, network and ssh key"
[ "$arch" = armhf ] || fail "$host reports architecture '$arch'; the package is for armhf (a BeagleBone Black runs armhf Debian): not installing"

echo "deploy: copying $(basename "$deb") to $host:$remote"
$scp_cmd "$deb" "$host:$remote" || fail "copying $deb to $host:$remote failed (exit $?); nothing was installed"

echo "deploy: installing it on $host and restarting crawl6"
# An edited /etc/crawl6/crawl6d.toml on the robot is kept (the package's new default lands beside
# it as crawl6d.toml.dpkg-dist, and dpkg says so) rather than a conffile prompt stalling the deploy.
# --allow-downgrades: the build being deployed is the one wanted, even if its version sorts lower
# (an older commit, or git hashes that do not sort); apt -y refuses a downgrade without it.
apt="apt-get install -y --reinstall --allow-downgrades -o Dpkg::Options::=--force-confdef -o Dpkg::Options::=--force-confold $remote"
# One session so that sudo asks at most once; exit 10/11 say which step failed. The postinst has
# (re)started crawl6 already but only warns when that fails; this restart (of a daemon that just
# came up with its outputs off) waits for READY=1 (Type=notify), so a failed start fails the deploy.
$ssh_cmd $tty "$host" "sudo sh -c '$apt || exit 10; systemctl restart crawl6.service || exit 11'"
status=$?
case $status in
  0) ;;
  10) fail "installing $remote on $host failed (apt-get's message is above); the service was not restarted" ;;
  255) fail "lost the ssh connection to $host during the install; check its state with: ssh $host dpkg -s crawl6" ;;
  11) fail "crawl6 did not start on $host after the install; see: ssh $host journalctl -u crawl6" ;;
  *) fail "install and restart on $host failed (exit $status; a wrong sudo password exits 1)" ;;
esac

$ssh_cmd "$host" systemctl --no-pager status crawl6.service ||
  fail "crawl6 is not running on $host after the restart; see: ssh $host journalctl -u crawl6"
echo "deploy: crawl6 $(basename "$deb" .deb | cut -d_ -f2) runs on $host"
