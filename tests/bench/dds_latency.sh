#!/usr/bin/env bash
# Neighbour-state latency, publish to receive, beside ddsperf (not a unit test).
#
#   tests/bench/dds_latency.sh [SECONDS] [TRUCKS]
#
# In the same window on this machine: convoy-launch runs TRUCKS convoyd on loopback and
# each truck records publish-to-receive latency of its neighbours' states (stamped at
# dds_write, taken in the DDS data-available listener); ddsperf ping/pong at the same
# 50 Hz with the same loopback configuration gives Cyclone's own round trip, halved for
# one way. Results in out/dds-latency/.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-30}
trucks=${2:-3}
for tool in ddsperf jq; do
  command -v "$tool" >/dev/null || { echo "$0: $tool missing; run ./toolchain/setup.sh" >&2; exit 2; }
done
launch=build/default/app/convoy-launch
[ -x "$launch" ] || { echo "$0: $launch missing; build first" >&2; exit 2; }
out=out/dds-latency
rm -rf "$out" && mkdir -p "$out"

export CYCLONEDDS_URI="file://$PWD/config/dds/loopback.xml"
ddsperf -D "$((seconds + 2))" pong > "$out/pong.txt" 2>&1 &
pong=$!
trap 'kill $pong 2>/dev/null || true' EXIT
"$launch" --trucks "$trucks" --duration "$seconds" --out "$out/launch" > "$out/launch.txt" 2>&1 &
launch_pid=$!
sleep 2
ddsperf -D "$((seconds - 4))" ping 50Hz > "$out/ping.txt" 2>&1
wait "$launch_pid"

# ddsperf prints per-second round-trip figures; one way = half of them.
field() {  # all values following the label $1 on the per-second latency lines
  awk -v key="$1" '/ size .* 50% /{ for (i = 1; i <= NF; i++) if ($i == key) print $(i+1) + 0 }' "$out/ping.txt"
}
n=$(field 50% | wc -l)
d50=$(field 50% | sort -g | awk -v n="$n" 'NR == int((n + 1) / 2) { printf "%.0f", $1 / 2 }')
d99=$(field 99% | sort -g | tail -1 | awk '{ printf "%.0f", $1 / 2 }')
dn=$(field cnt | awk '{ s += $1 } END { print s + 0 }')

{
  echo "publish -> receive latency [us], ${seconds} s, ${trucks} trucks on loopback, $(nproc) CPUs"
  printf '%-34s %6s %6s %8s\n' "" p50 p99 samples
  for f in "$out"/launch/truck*.json; do
    printf '%-34s %6s %6s %8s\n' "convoyd $(jq -r '"truck \(.truck)"' "$f") (its neighbours)" \
      "$(jq -r '.link_latency_us.p50' "$f")" "$(jq -r '.link_latency_us.p99' "$f")" "$(jq -r '.link_latency_us.samples' "$f")"
  done
  printf '%-34s %6s %6s %8s\n' "ddsperf ping/pong 50 Hz, RTT/2" "$d50" "$d99" "$dn"
  echo "(ddsperf: median of its per-second p50, largest per-second p99)"
} | tee "$out/summary.txt"
