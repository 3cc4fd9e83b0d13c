#!/usr/bin/env bash
# convoy-truck-config (test deploy.truck_config): the per-truck files convoyd@<i>.service
# reads, made from the shipped truck file; convoyd takes the result; bad values refused.
#
#   tests/deploy/check_truck_config.sh SOURCE_DIR CONVOYD
set -euo pipefail
src=${1:?usage: check_truck_config.sh SOURCE_DIR CONVOYD}
convoyd=${2:?usage: check_truck_config.sh SOURCE_DIR CONVOYD}
tool=$src/toolchain/convoy-truck-config
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "check_truck_config: $*" >&2; exit 1; }

"$tool" --truck 2 --convoy-size 3 --convoy-id 7 --can can1 --from "$src/config/truck.yaml" --out "$work" >/dev/null
y=$work/truck-2.yaml
grep -q '^  index: 2 ' "$y" || fail "truck.index not 2"
grep -q '^  convoy_size: 3 ' "$y" || fail "truck.convoy_size not 3"
grep -q '^  can_interface: can1 ' "$y" || fail "devices.can_interface not can1"
grep -q '^hal: vesc ' "$y" || fail "hal not vesc"
grep -qx 'CONVOY_ID=7' "$work/truck-2.env" || fail "CONVOY_ID not in the env file"
# Every other line as shipped (the header and the absolute controller file aside).
changed=$(diff <(tail -n +2 "$y") "$src/config/truck.yaml" | grep -c '^>' || true)
((changed == 5)) || fail "expected 5 changed lines, found $changed"
# convoyd reads it (mock HAL: this machine has no CAN).
"$convoyd" --config "$y" --hal mock --comms off --profile 1 >"$work/out" 2>&1 || { cat "$work/out" >&2; fail "convoyd refused the file"; }

# Refused: a truck beyond the convoy, an existing file without --force, a bad interface.
if "$tool" --truck 4 --convoy-size 3 --convoy-id 7 --from "$src/config/truck.yaml" --out "$work" 2>"$work/err"; then
  fail "truck 4 of 3 was accepted"
fi
grep -q -- "--truck '4': expected 1..--convoy-size (3)" "$work/err" || fail "unexpected message: $(cat "$work/err")"
if "$tool" --truck 2 --convoy-size 3 --convoy-id 7 --from "$src/config/truck.yaml" --out "$work" 2>"$work/err"; then
  fail "an existing file was replaced without --force"
fi
grep -q "truck-2.yaml exists" "$work/err" || fail "unexpected message: $(cat "$work/err")"
if "$tool" --truck 1 --convoy-size 3 --convoy-id 7 --can 'can0;rm' --from "$src/config/truck.yaml" --out "$work" 2>/dev/null; then
  fail "a bad interface name was accepted"
fi
echo "check_truck_config: ok"
