#!/bin/sh
# package_test.sh BUILD_DIR OUT_DIR: builds the Debian package with cpack (as `make package`
# does) into OUT_DIR and checks its control data: dependencies computed by dpkg-shlibdeps, the
# configuration a conffile, maintainer scripts that never enable or start the service, and no
# lintian error.
set -eu
build=$1
out=$2
rm -rf "$out"
mkdir -p "$out"
if ! command -v dpkg-deb >/dev/null || ! command -v dpkg-shlibdeps >/dev/null; then
  echo "dpkg-deb or dpkg-shlibdeps not found: skipped"; exit 0
fi
cpack -G DEB --config "$build/CPackConfig.cmake" -B "$out" >"$out.log" 2>&1 || {
  cat "$out.log"; echo "FAIL: cpack"; exit 1; }
deb=$(ls "$out"/fbpf_*.deb)
fail=0
depends=$(dpkg-deb -f "$deb" Depends)
for lib in libc6 libsystemd0 libusb-1.0-0 libopencv-core; do
  case "$depends" in *"$lib"*) ;; *) echo "FAIL: Depends lacks $lib: $depends"; fail=1 ;; esac
done
if [ "$(dpkg-deb -I "$deb" conffiles)" != "/etc/fbpf/fbpf.toml" ]; then
  echo "FAIL: conffiles"; dpkg-deb -I "$deb" conffiles || true; fail=1
fi
dpkg-deb -c "$deb" | grep ' ./etc/fbpf/fbpf.toml$' >/dev/null || { echo "FAIL: no /etc/fbpf/fbpf.toml"; fail=1; }
for script in postinst prerm postrm; do
  text=$(dpkg-deb -I "$deb" $script) || { echo "FAIL: no $script"; fail=1; continue; }
  if printf '%s\n' "$text" | grep -v '^ *#' | grep -Eq 'systemctl +(enable|start|restart)'; then
    echo "FAIL: $script enables or starts the service"; fail=1
  fi
done
dpkg-deb -I "$deb" postinst | grep 'systemd-sysusers fbpf.conf' >/dev/null || { echo "FAIL: postinst makes no user"; fail=1; }
# prerm on "remove" stops every running instance, then the single daemon. Played here against
# a fake systemctl and deb-systemd-invoke on PATH that record what they are asked; the script's
# "is systemd running" test is forced true in a copy, as this machine's PID 1 is not systemd.
fake=$out/prerm-fake
mkdir -p "$fake"
cat >"$fake/systemctl" <<'FAKE'
#!/bin/sh
echo "fbpfd@cf1.service loaded active running fbpfd for vehicle cf1"
echo "fbpfd@cf2.service loaded active running fbpfd for vehicle cf2"
FAKE
cat >"$fake/deb-systemd-invoke" <<'FAKE'
#!/bin/sh
echo "$*" >>"$(dirname "$0")/invoked"
FAKE
chmod +x "$fake/systemctl" "$fake/deb-systemd-invoke"
dpkg-deb -I "$deb" prerm | sed 's|\[ -d /run/systemd/system \]|true|' >"$fake/prerm"
PATH="$fake:$PATH" sh "$fake/prerm" remove
want_stops=$(printf 'stop fbpfd@cf1.service\nstop fbpfd@cf2.service\nstop fbpfd.service')
if test "$(cat "$fake/invoked" 2>/dev/null)" != "$want_stops"; then
  echo "FAIL: prerm remove stopped: $(cat "$fake/invoked" 2>/dev/null) (want the instances, then fbpfd)"
  fail=1
fi
# lintian (scripts/deps/package.txt): no error; warnings printed (each is explained in
# packaging/debian/lintian-overrides or the README's note on the package).
if command -v lintian >/dev/null; then
  if ! lintian --fail-on error --tag-display-limit 0 "$deb" >"$out/lintian.txt" 2>&1; then
    echo "FAIL: lintian reports errors:"; fail=1
  fi
  cat "$out/lintian.txt"
else
  echo "lintian not installed (scripts/setup.sh): not checked"
fi
test $fail -eq 0 && echo "package ok: $deb"
exit $fail
