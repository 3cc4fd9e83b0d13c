#!/usr/bin/env bash
# The .deb as a truck would get it (test deploy.deb): built by CPack from this build tree,
# unpacked into a scratch root and checked there: the files, Debian's names in Depends,
# every file under /etc a conffile, the binaries run, and every unit passes
# `systemd-analyze verify --root` against the package's own binaries without a word.
#
#   tests/deploy/check_deb.sh BUILD_DIR
set -euo pipefail
build=${1:?usage: check_deb.sh BUILD_DIR}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_deb: $*" >&2; exit 1; }

cpack -G DEB -B "$work/pkg" --config "$build/CPackConfig.cmake" >"$work/cpack.log" 2>&1 ||
  { cat "$work/cpack.log" >&2; fail "cpack failed"; }
deb=$(ls "$work"/pkg/convoy_*.deb)
root=$work/root
mkdir "$root"
dpkg-deb -x "$deb" "$root"
dpkg-deb -e "$deb" "$work/control"

for f in usr/bin/convoyd usr/bin/convoy-sim usr/bin/convoy-launch usr/bin/convoy-station usr/bin/convoy-log \
         usr/bin/convoy-can usr/bin/convoy-keys usr/bin/convoy-truck-config etc/convoy/truck.yaml etc/convoy/controller.yaml \
         etc/convoy/dds/mesh.xml etc/convoy/scenarios/infinity.yaml usr/lib/sysusers.d/convoy.conf; do
  [[ -e $root/$f ]] || fail "$f is not in the package"
done

depends=$(dpkg-deb -f "$deb" Depends)
for d in libddsc0debian libyaml-cpp openssl iproute2 libstdc++6 libsystemd0; do
  grep -q "$d" <<<"$depends" || fail "Depends lacks $d: $depends"
done

while IFS= read -r f; do
  grep -qxF "/$f" "$work/control/conffiles" || fail "/$f is not a conffile (dpkg would overwrite a truck's edits)"
done < <(cd "$root" && find etc -type f | sort)

"$root/usr/bin/convoyd" --help >/dev/null || fail "the packaged convoyd does not run"
"$root/usr/bin/convoy-keys" --help >/dev/null || fail "the packaged convoy-keys does not run"

mapfile -t units < <(cd "$root/usr/lib/systemd/system" && ls -- *.service)
((${#units[@]} > 0)) || fail "no systemd units in the package"
# The scratch root has the package alone: the host's targets and slices stand in for the
# rest of a system (verify looks up sysinit.target and friends under --root).
for f in /usr/lib/systemd/system/*.target /usr/lib/systemd/system/*.slice /usr/lib/systemd/system/*.socket; do
  [[ -e $root/usr/lib/systemd/system/${f##*/} ]] || cp -- "$f" "$root/usr/lib/systemd/system/"
done
# Programs the units run that other packages bring (ip from iproute2): present on this
# host, from a package the .deb depends on, copied in.
while IFS= read -r exe; do
  [[ -e $root$exe ]] && continue
  # merged /usr: dpkg may know /usr/sbin/ip as /sbin/ip
  owner=$(dpkg -S "$exe" 2>/dev/null || dpkg -S "${exe#/usr}" 2>/dev/null) ||
    fail "a unit runs $exe, which no package on this host has"
  owner=${owner%%:*}
  grep -qw "$owner" <<<"$depends" || fail "a unit runs $exe from $owner, which Depends does not name"
  mkdir -p "$root${exe%/*}"
  cp -L -- "$exe" "$root$exe"
done < <(sed -n 's/^Exec[A-Za-z]*=[-@+!:]*\([^ ]*\).*/\1/p' "$root"/usr/lib/systemd/system/*.service | grep '^/' | sort -u)
out=$(systemd-analyze verify --root="$root" "${units[@]}" 2>&1) || fail "systemd-analyze verify failed: $out"
[[ -z $out ]] || fail "systemd-analyze verify: $out"

echo "check_deb: ${deb##*/}: $(dpkg-deb -c "$deb" | grep -vc '/$') files, units ${units[*]}; Depends: $depends"
