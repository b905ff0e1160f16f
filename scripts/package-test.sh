#!/usr/bin/env bash
# Checks the firmware's .deb on the host: its contents and control files, lintian, and an
# installation, a reinstallation over a changed configuration and a purge in a scratch
# root (dpkg --root with --force-script-chrootless, so the maintainer scripts run with
# DPKG_ROOT set and change only that root). Prints what it checks; exit 1 on a failure.
#
#   scripts/package-test.sh [DEB]
#
# Without DEB it makes the host's package from the release build (cpack; the same files
# and maintainer scripts as the arm64 one of the aarch64-package preset, which takes
# minutes to build). An arm64 DEB is checked the same way (installed with
# --force-architecture: nothing of it runs).
set -euo pipefail
cd "$(dirname "$0")/.."

work=$(mktemp -d "${TMPDIR:-/tmp}/am-package.XXXXXX")
trap 'rm -rf "$work"' EXIT
failed=0
check() {  # check DESCRIPTION COMMAND...
  local what="$1"
  shift
  if "$@"; then
    echo "package-test: ok   $what"
  else
    echo "package-test: FAIL $what"
    failed=1
  fi
}

deb="${1:-}"
if [[ -z "$deb" ]]; then
  [[ -x build/release/app/avatar-mirror ]] || {
    echo "package-test: build/release is not built (scripts/build.sh release)" >&2
    exit 1
  }
  cmake --preset release -DAM_WERROR=ON >/dev/null
  (cd build/release && cpack -G DEB -B "$work/cpack" >"$work/cpack.log") ||
    { cat "$work/cpack.log"; exit 1; }
  deb=$(ls "$work"/cpack/avatar-mirror_*.deb)
fi
[[ -f "$deb" ]] || { echo "package-test: $deb: no such package" >&2; exit 1; }
echo "package-test: $deb"

# --- contents ---------------------------------------------------------------------------
dpkg-deb -c "$deb" | awk '{print $1, $6}' | grep -v '/$' | sed 's| \./| /|' | sort >"$work/contents"
cat >"$work/expected" <<'EOF'
-rw-r--r-- /etc/avatar-mirror/avatar-mirror.toml
-rw-r--r-- /usr/lib/systemd/system/avatar-mirror.service
-rw-r--r-- /usr/lib/udev/rules.d/60-avatar-mirror.rules
-rw-r--r-- /usr/lib/avatar-mirror/camera-libcamera.so
-rw-r--r-- /usr/lib/sysusers.d/avatar-mirror.conf
-rw-r--r-- /usr/share/avatar-mirror/avatar/LICENSE.Apache-2.0.txt
-rw-r--r-- /usr/share/avatar-mirror/avatar/NOTICE
-rw-r--r-- /usr/share/avatar-mirror/avatar/canonical_face_model.obj
-rw-r--r-- /usr/share/avatar-mirror/avatar/features.csv
-rw-r--r-- /usr/share/avatar-mirror/avatar/ibug68_to_mediapipe.csv
-rw-r--r-- /usr/share/avatar-mirror/avatars/NOTICE
-rw-r--r-- /usr/share/avatar-mirror/avatars/builtin.bin
-rw-r--r-- /usr/share/avatar-mirror/avatars/cartoon.bin
-rw-r--r-- /usr/share/avatar-mirror/avatars/mannequin.bin
-rw-r--r-- /usr/share/avatar-mirror/eigenfaces.bin
-rw-r--r-- /usr/share/avatar-mirror/landmarks.bin
-rw-r--r-- /usr/share/avatar-mirror/skin_ht.bin
-rw-r--r-- /usr/share/doc/avatar-mirror/README.md
-rw-r--r-- /usr/share/doc/avatar-mirror/changelog.gz
-rw-r--r-- /usr/share/doc/avatar-mirror/copyright
-rw-r--r-- /usr/share/lintian/overrides/avatar-mirror
-rwxr-xr-x /usr/bin/avatar-mirror
-rwxr-xr-x /usr/bin/avatar-tool
EOF
sort -o "$work/expected" "$work/expected"
check "the files and their modes are exactly the expected 23" \
  diff -u "$work/expected" "$work/contents"
dpkg-deb -e "$deb" "$work/control"
check "the configuration is the one conffile" \
  diff <(echo /etc/avatar-mirror/avatar-mirror.toml) "$work/control/conffiles"
for s in postinst prerm postrm; do
  check "$s is executable and parses (sh -n)" bash -c "[ -x '$work/control/$s' ] && sh -n '$work/control/$s'"
done
check "it depends on systemd and init-system-helpers (deb-systemd-helper)" \
  bash -c "dpkg-deb -f '$deb' Depends | grep -q 'systemd, init-system-helpers'"
mkdir "$work/files"
dpkg-deb -x "$deb" "$work/files"
# verify wants ExecStart's program to exist: the unit is verified pointing at the
# extracted one, otherwise as packaged.
sed "s|/usr/bin/avatar-mirror|$work/files/usr/bin/avatar-mirror|g" \
  "$work/files/usr/lib/systemd/system/avatar-mirror.service" >"$work/avatar-mirror.service"
check "the unit passes systemd-analyze verify" bash -c \
  "systemd-analyze verify '$work/avatar-mirror.service' >'$work/verify' 2>&1 || { cat '$work/verify'; false; }"
# The hardening holds (docs/hardening.md): an exposure of 1.0 or lower (--threshold is
# ten times the printed level).
check "the unit's exposure is 1.0 or lower (systemd-analyze security: $(systemd-analyze security --offline=yes "$work/avatar-mirror.service" 2>/dev/null | sed -n 's/.*Overall exposure level for [^:]*: //p'))" \
  bash -c "systemd-analyze security --offline=yes --threshold=10 --no-pager '$work/avatar-mirror.service' >'$work/security' 2>&1 ||
           { grep -v '✓' '$work/security'; false; }"

# --- lintian ----------------------------------------------------------------------------
if command -v lintian >/dev/null; then
  # Warnings fail too; the package's own overrides (no manual pages) are each explained in
  # packaging/lintian-overrides. Lintian warns when run as root: that line is dropped.
  lintian --fail-on error,warning "$deb" \
    >"$work/lintian" 2>&1 && rc=0 || rc=$?
  grep -v 'running with root privileges' "$work/lintian" || true
  check "lintian: no error or warning" test "$rc" -eq 0
else
  echo "package-test: FAIL lintian is not installed (scripts/setup.sh installs it)"
  failed=1
fi

# --- install, reinstall over a changed configuration, purge: in a scratch root -------------
root="$work/root"
mkdir -p "$root/var/lib/dpkg/updates" "$root/var/lib/dpkg/info" "$root/etc"
touch "$root/var/lib/dpkg/status"
# A base system's accounts (Debian 12's numbers): the device groups but gpio exist.
printf 'root:x:0:0:root:/root:/bin/bash\n' >"$root/etc/passwd"
printf 'root:*:19000:0:99999:7:::\n' >"$root/etc/shadow"
printf 'root:x:0:\nvideo:x:44:\nrender:x:105:\ninput:x:104:\n' >"$root/etc/group"
printf 'root:*::\nvideo:!::\nrender:!::\ninput:!::\n' >"$root/etc/gshadow"
dpkgr=(dpkg --root="$root" --force-script-chrootless --force-depends --force-architecture
       --log=/dev/null)
check "dpkg -i into the scratch root" bash -c "$(printf '%q ' "${dpkgr[@]}") -i '$deb' >'$work/install.log' 2>&1 || { cat '$work/install.log'; false; }"
check "the files are there" test -x "$root/usr/bin/avatar-mirror" -a -f "$root/usr/lib/systemd/system/avatar-mirror.service" \
  -a -f "$root/etc/avatar-mirror/avatar-mirror.toml" -a -f "$root/usr/share/avatar-mirror/landmarks.bin"
check "the user avatar-mirror was made (sysusers), with no login shell" \
  grep -Eq '^avatar-mirror:x:[0-9]+:[0-9]+:Avatar mirror kiosk:/:/usr/sbin/nologin$' "$root/etc/passwd"
for g in video render input gpio; do
  check "avatar-mirror is in group $g" grep -Eq "^$g:x:[0-9]+:(.*,)?avatar-mirror(,.*)?$" "$root/etc/group"
done
check "the unit is enabled (multi-user.target.wants)" \
  test -L "$root/etc/systemd/system/multi-user.target.wants/avatar-mirror.service"
check "dpkg records the conffile" bash -c \
  "dpkg-query --admindir='$root/var/lib/dpkg' -W -f='\${Conffiles}' avatar-mirror | grep -q '/etc/avatar-mirror/avatar-mirror.toml [0-9a-f]'"

echo '# changed by the technician' >>"$root/etc/avatar-mirror/avatar-mirror.toml"
check "a reinstallation keeps the changed configuration" bash -c \
  "$(printf '%q ' "${dpkgr[@]}") --force-confold -i '$deb' >'$work/reinstall.log' 2>&1 &&
   grep -q 'changed by the technician' '$root/etc/avatar-mirror/avatar-mirror.toml' || { cat '$work/reinstall.log'; false; }"

check "dpkg --purge" bash -c "$(printf '%q ' "${dpkgr[@]}") --purge avatar-mirror >'$work/purge.log' 2>&1 || { cat '$work/purge.log'; false; }"
left=$(cd "$root" && find . -path ./var/lib/dpkg -prune -o \( -type f -o -type l \) -print |
       grep -v -e '^./etc/.pwd.lock$' -e '^./etc/passwd' -e '^./etc/shadow' -e '^./etc/group' -e '^./etc/gshadow' || true)
check "purge leaves no file of the package (left: ${left:-none})" test -z "$left"
check "purge removes the user and its group" \
  bash -c "! grep -q '^avatar-mirror:' '$root/etc/passwd' && ! grep -q '^avatar-mirror:' '$root/etc/group'"
check "purge keeps the shared device group gpio" grep -q '^gpio:' "$root/etc/group"

[[ $failed -eq 0 ]] && echo "package-test: all passed" || echo "package-test: failed"
exit $failed
