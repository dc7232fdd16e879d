#!/usr/bin/env bash
# scripts/clean-root-install.sh [DEB] [DIR]: installs fbpf's Debian package in a clean Debian 12
# root and checks that it works there (issue 16, point 2). Not part of `make test`: it takes
# minutes and needs root and debootstrap (scripts/deps/package.txt).
#   DEB  the package (default: build/release/fbpf_*.deb, as `make package` leaves it)
#   DIR  its own directory (default: build/clean-root): DIR/root is the new root, DIR/cache
#        debootstrap's downloads (kept, so a second run downloads less). Nothing else on the
#        host is changed; the root is made afresh on every run.
# Steps: debootstrap --variant=minbase bookworm from the host's configured Debian mirror; apt
# installs the .deb there (dependencies resolved from the same mirror); then, inside the root:
# dpkg's state, the user and groups the unit needs, the conffile, the udev rules,
# `systemd-analyze verify` of the unit, `systemctl --root` enable / list-unit-files (the package
# itself enables nothing), `fbpfd --check-config --config /etc/fbpf/fbpf.toml`, and removal.
# Exit 0: all passed.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
deb=${1:-}
dir=${2:-$here/build/clean-root}
if [[ -z "$deb" ]]; then
  deb=$(ls "$here"/build/release/fbpf_*.deb 2>/dev/null | head -n 1 || true)
fi
if [[ -z "$deb" || ! -f "$deb" ]]; then
  echo "clean-root: no package; build one first: make package (or pass DEB)" >&2
  exit 2
fi
[[ $(id -u) -eq 0 ]] || { echo "clean-root: needs root (debootstrap, chroot)" >&2; exit 2; }
command -v debootstrap >/dev/null || { echo "clean-root: debootstrap not installed (scripts/setup.sh)" >&2; exit 2; }

# The host's Debian mirror: the first URIs of a deb822 source for bookworm, else sources.list.
mirror=$(awk '/^URIs:/ {u=$2} /^Suites:/ && / bookworm( |$)/ && u {print u; exit}' \
  /etc/apt/sources.list.d/*.sources 2>/dev/null || true)
if [[ -z "$mirror" ]]; then
  mirror=$(awk '$1 == "deb" && $3 == "bookworm" {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
fi
mirror=${mirror:-http://deb.debian.org/debian}
security=$(awk '/^URIs:/ {u=$2} /^Suites:/ && /bookworm-security/ && u {print u; exit}' \
  /etc/apt/sources.list.d/*.sources 2>/dev/null || true)

root=$dir/root
mkdir -p "$dir/cache"
rm -rf "$root"
step() { printf '\n== %s\n' "$*"; }
fail=0
check() {  # check WHAT COMMAND...: runs it, prints its output, counts a failure
  local what=$1; shift
  local out
  if out=$("$@" 2>&1); then
    printf 'ok   %s\n' "$what"
  else
    printf 'FAIL %s\n' "$what"; fail=1
  fi
  [[ -n "$out" ]] && printf '%s\n' "$out" | sed 's/^/     /'
  return 0
}
in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 "$@"; }

step "debootstrap --variant=minbase bookworm $root $mirror"
start=$(date +%s)
debootstrap --variant=minbase --cache-dir="$dir/cache" bookworm "$root" "$mirror" >"$dir/debootstrap.log" 2>&1 || {
  tail -n 20 "$dir/debootstrap.log"; echo "FAIL: debootstrap"; exit 1; }
echo "minbase root made in $(( $(date +%s) - start )) s ($(du -sm "$root" | cut -f1) MiB)"
{
  echo "deb $mirror bookworm main"
  echo "deb $mirror bookworm-updates main"
  [[ -n "$security" ]] && echo "deb $security bookworm-security main"
} >"$root/etc/apt/sources.list"
# No service may start inside the root (Debian's policy-rc.d convention).
printf '#!/bin/sh\nexit 101\n' >"$root/usr/sbin/policy-rc.d"
chmod 0755 "$root/usr/sbin/policy-rc.d"

step "apt-get install ./$(basename "$deb") (dependencies from the mirror)"
cp "$deb" "$root/tmp/"
start=$(date +%s)
if ! in_root sh -c "DEBIAN_FRONTEND=noninteractive apt-get update -q && \
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends /tmp/$(basename "$deb")" \
    >"$dir/apt.log" 2>&1; then
  tail -n 30 "$dir/apt.log"; echo "FAIL: apt-get install"; exit 1
fi
echo "installed in $(( $(date +%s) - start )) s; $(grep -c '^Setting up' "$dir/apt.log") packages set up"
# (apt's "Can not write log (Is /dev/pts mounted?)" only says the root has no /dev/pts.)
grep -E '^(Setting up fbpf|W:|E:)' "$dir/apt.log" | grep -v 'Is /dev/pts mounted' || true
rm -f "$root/tmp/$(basename "$deb")"

step "checks inside the root"
check "dpkg: fbpf installed" in_root dpkg-query -W -f='${Package} ${Version} ${db:Status-Status}\n' fbpf
check "user fbpf (sysusers.d, postinst)" in_root getent passwd fbpf
check "groups fbpf, plugdev, video (User=, SupplementaryGroups=)" in_root getent group fbpf plugdev video
check "conffile /etc/fbpf/fbpf.toml" in_root sh -c 'dpkg-query -W -f="\${Conffiles}\n" fbpf | grep -q "/etc/fbpf/fbpf.toml" && echo "$(dpkg-query -W -f="\${Conffiles}\n" fbpf | sed /^$/d)"'
check "udev rules installed" in_root ls -l /usr/lib/udev/rules.d/70-fbpf.rules
check "the unit is not enabled by the package" in_root sh -c '! systemctl is-enabled fbpfd.service'
check "systemd-analyze verify fbpfd.service" in_root systemd-analyze verify /usr/lib/systemd/system/fbpfd.service
check "systemd-analyze security --offline=yes" in_root sh -c \
  'systemd-analyze security --offline=yes /usr/lib/systemd/system/fbpfd.service | tail -n 1'
check "systemctl --root enable fbpfd.service" systemctl --root="$root" enable fbpfd.service
check "systemctl --root list-unit-files fbpfd.service" systemctl --root="$root" list-unit-files fbpfd.service
check "fbpfd --check-config --config /etc/fbpf/fbpf.toml" in_root fbpfd --check-config --config /etc/fbpf/fbpf.toml
check "fbpfctl --version" in_root fbpfctl --version
check "apt-get remove fbpf (prerm, postrm)" in_root sh -c \
  'DEBIAN_FRONTEND=noninteractive apt-get remove -y -q fbpf >/dev/null 2>&1 && ! test -e /usr/bin/fbpfd && test -e /etc/fbpf/fbpf.toml && echo "removed; /etc/fbpf/fbpf.toml kept until purge"'

if ((fail)); then
  echo; echo "clean-root: FAILED (root left in $root)"; exit 1
fi
echo; echo "clean-root: all checks passed (root left in $root; remove it with rm -rf)"
