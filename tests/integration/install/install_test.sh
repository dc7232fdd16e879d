#!/bin/sh
# install_test.sh BUILD_DIR DESTDIR: installs BUILD_DIR with prefix /usr into DESTDIR, checks
# the tree, then runs the installed fbpfd --check-config on the installed configuration.
set -eu
build=$1
dest=$2
rm -rf "$dest"
DESTDIR=$dest cmake --install "$build" --prefix /usr >"$dest.log" 2>&1 || {
  cat "$dest.log"; echo "FAIL: cmake --install"; exit 1; }

fail=0
want() { # want TEST PATH: the path exists as TEST says (-x, -f, -d)
  if ! test "$1" "$dest$2"; then echo "FAIL: missing $2 ($1)"; fail=1; fi
}
for exe in fbpfd fbpfctl fbpf; do want -x /usr/bin/$exe; done
want -f /etc/fbpf/fbpf.toml
want -f /usr/share/fbpf/sim.toml
want -f /usr/share/doc/fbpf/copyright
want -f /usr/share/doc/fbpf/changelog.gz
want -f /usr/share/fbpf/arenas/paper.toml
want -f /usr/share/fbpf/calibration/sim_fisheye_120.yaml
want -f /usr/lib/systemd/system/fbpfd.service
want -f /usr/lib/systemd/system/fbpfd@.service
want -f /usr/lib/sysusers.d/fbpf.conf
want -f /usr/lib/udev/rules.d/70-fbpf.rules
for tool in fbpf fbpfd fbpfctl; do
  want -f /usr/share/man/man1/$tool.1.gz
  want -f /usr/share/bash-completion/completions/$tool
done
# Nothing lands beside the FHS places (no /usr/etc, no /usr/local).
for bad in /usr/etc /usr/local; do
  if test -e "$dest$bad"; then echo "FAIL: $bad installed"; fail=1; fi
done
unit=$dest/usr/lib/systemd/system/fbpfd.service
if ! grep -qx 'ExecStart=/usr/bin/fbpfd --config /etc/fbpf/fbpf.toml' "$unit"; then
  echo "FAIL: ExecStart of the unit:"; grep ExecStart "$unit" || true; fail=1
fi
instance=$dest/usr/lib/systemd/system/fbpfd@.service
if ! grep -qx 'ExecStart=/usr/bin/fbpfd --config /etc/fbpf/%i.toml --socket /run/fbpf/%i.sock' \
    "$instance"; then
  echo "FAIL: ExecStart of the instance unit:"; grep ExecStart "$instance" || true; fail=1
fi
# The instance unit carries the single unit's hardening, every line of it.
sed -n '/^# fbpfd@.service shares the lines from here/,/^\[Install\]/p' "$unit" | sed 1d \
  >"$dest.shared"
missing=$(grep -vxF -f "$instance" "$dest.shared" | grep -v '^$' || true)
if test "$(wc -l <"$dest.shared")" -lt 10 || test -n "$missing"; then
  echo "FAIL: fbpfd@.service lacks fbpfd.service's hardening: $missing"; fail=1
fi
rm -f "$dest.shared"
# /run/fbpf is shared by the single daemon and the instances: a unit that stops must not take
# the others' sockets with it (systemd removes an unpreserved RuntimeDirectory= on stop).
for u in "$unit" "$instance"; do
  if ! grep -qx 'RuntimeDirectory=fbpf' "$u" || ! grep -qx 'RuntimeDirectoryPreserve=yes' "$u"; then
    echo "FAIL: $(basename "$u") does not preserve the shared /run/fbpf"; fail=1
  fi
done
if ! grep -q '^u fbpf ' "$dest/usr/lib/sysusers.d/fbpf.conf"; then
  echo "FAIL: no user fbpf in sysusers.d"; fail=1
fi

# The installed daemon and configuration; also sim.toml, whose calibration is beside it.
for config in "$dest/etc/fbpf/fbpf.toml" "$dest/usr/share/fbpf/sim.toml"; do
  if ! "$dest/usr/bin/fbpfd" --check-config --config "$config"; then
    echo "FAIL: fbpfd --check-config --config $config"; fail=1
  fi
done
# The installed unit, its ExecStart pointed at the installed fbpfd (verify checks that it
# exists): `systemd-analyze verify` clean, `security` exposure at most 2.5 (issue #16).
if command -v systemd-analyze >/dev/null; then
  # Both units: fbpfd.service, and fbpfd@.service as the instance fbpfd@cf1.
  mkdir -p "$dest.unit"
  for u in fbpfd.service fbpfd@.service:fbpfd@cf1.service; do
    name=${u%%:*}
    checked=$dest.unit/${u##*:}
    sed "s|^ExecStart=/usr/bin/fbpfd|ExecStart=$dest/usr/bin/fbpfd|" \
      "$dest/usr/lib/systemd/system/$name" >"$checked"
    # Clean: an unknown or misspelt key is only a warning (exit 0), so any output fails too.
    if ! systemd-analyze verify "$checked" >"$dest.verify" 2>&1 || test -s "$dest.verify"; then
      cat "$dest.verify"; echo "FAIL: systemd-analyze verify $name"; fail=1
    fi
    if ! systemd-analyze security --offline=yes --threshold=25 "$checked" >"$dest.security" 2>&1
    then
      tail -1 "$dest.security"; echo "FAIL: $name: exposure above 2.5"; fail=1
    fi
    echo "$name: $(tail -1 "$dest.security")"
  done
  rm -rf "$dest.unit"
else
  echo "systemd-analyze not found: the unit's verify and security checks skipped"
fi

test $fail -eq 0 && echo "install tree ok: $dest"
exit $fail
