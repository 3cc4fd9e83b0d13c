#!/usr/bin/env bash
# Neighbour-state latency, publish to receive, beside ddsperf (not a unit test).
#
#   tests/bench/dds_latency.sh [SECONDS] [TRUCKS]
#
# In the same window on this machine: convoy-launch runs TRUCKS convoyd on loopback and
# each truck records publish-to-receive latency of its neighbours' states (stamped at
# dds_write, taken in the DDS data-available listener). At the same time, with the same
# loopback configuration and at the same 50 Hz, Cyclone's own tool two ways:
#   * ddsperf ping/pong: the round trip, halved. ddsperf prints it already halved (its
#     process_pong records (now - ping timestamp) / 2), so its 50% and 99% columns are
#     used as printed. Half a round trip averages a cold leg (the pong's CPU idle since
#     the last ping) and a warm one (the ping's CPU idle only while the pong was on its
#     way), so it is below a cold one-way figure.
#   * ddsperf pub with two `sub -l` (best effort): one way, write timestamp to receive on
#     the same clock, the quantity convoyd measures, with a middle truck's fan-out of two
#     readers (the second one reached waits for the first send); in a domain of its own,
#     as ddsperf requires every ddsperf in a domain to match all its endpoints.
# Then DDS Security's cost: convoy-launch alone twice more, with its throw-away keys (the
# default: authenticated, access-controlled, encrypted) and with --no-security.
# Results in out/dds-latency/.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-30}
trucks=${2:-3}
for tool in ddsperf jq; do
  command -v "$tool" >/dev/null || { echo "$0: $tool missing; run ./toolchain/setup.sh" >&2; exit 2; }
done
launch=build/default/app/convoy-launch
[ -x "$launch" ] || { echo "$0: $launch missing; build first" >&2; exit 2; }
[ "$seconds" -ge 16 ] || { echo "$0: SECONDS must be at least 16" >&2; exit 2; }
out=out/dds-latency
rm -rf "$out" && mkdir -p "$out"

export CYCLONEDDS_URI="file://$PWD/config/dds/loopback.xml"
pids=()
trap 'kill "${pids[@]}" 2>/dev/null || true' EXIT
"$launch" --trucks "$trucks" --duration "$seconds" --out "$out/launch" > "$out/launch.txt" 2>&1 &
launch_pid=$!
pids+=("$launch_pid")
sleep 2
window=$((seconds - 4))
ddsperf -D "$((window + 1))" pong > "$out/pong.txt" 2>&1 &
pids+=($!)
for k in 1 2; do
  ddsperf -i 1 -u -l -D "$((window + 1))" sub > "$out/sub$k.txt" 2>&1 &
  pids+=($!)
done
ddsperf -i 1 -u -D "$window" pub 50Hz > "$out/pub.txt" 2>&1 &
pids+=($!)
ddsperf -D "$window" ping 50Hz > "$out/ping.txt" 2>&1 || echo "$0: ddsperf ping failed, see $out/ping.txt" >&2
launch_rc=0
wait "$launch_pid" || launch_rc=$?
for p in "${pids[@]}"; do wait "$p" || true; done
pids=()
[ "$launch_rc" -eq 0 ] || echo "$0: convoy-launch exited $launch_rc, see $out/launch.txt" >&2

# Per-second latency lines of ddsperf: "... 50% X ... 99% Y ... cnt N".
field() {  # file, line pattern, label: every value following the label on those lines
  awk -v pat="$2" -v key="$3" '$0 ~ pat { for (i = 1; i <= NF; i++) if ($i == key) print $(i+1) + 0 }' "$1"
}
median() { sort -g | awk '{ a[NR] = $1 } END { if (NR) printf "%.0f", a[int((NR + 1) / 2)] }'; }
largest() { sort -g | tail -1 | awk '{ printf "%.0f", $1 }'; }
total() { awk '{ s += $1 } END { print s + 0 }'; }
pp50=$(field "$out/ping.txt" ' size .* 50% ' 50% | median)
pp99=$(field "$out/ping.txt" ' size .* 50% ' 99% | largest)
ppn=$(field "$out/ping.txt" ' size .* 50% ' cnt | total)
ps50=$(cat "$out"/sub1.txt "$out"/sub2.txt | field /dev/stdin ' sublat ' 50% | median)
ps99=$(cat "$out"/sub1.txt "$out"/sub2.txt | field /dev/stdin ' sublat ' 99% | largest)
psn=$(cat "$out"/sub1.txt "$out"/sub2.txt | field /dev/stdin ' sublat ' cnt | total)
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { if (b > 0) printf "%.2f", a / b; else printf "-" }'; }

{
  echo "publish -> receive latency [us], ${seconds} s, ${trucks} trucks on loopback, $(nproc) CPUs"
  printf '%-36s %6s %6s %8s %10s %10s\n' "" p50 p99 samples "/ pingpong" "/ pub-sub"
  for f in "$out"/launch/truck*.json; do
    p50=$(jq -r '.link_latency_us.p50' "$f")
    printf '%-36s %6s %6s %8s %10s %10s\n' "convoyd $(jq -r '"truck \(.truck)"' "$f") (its neighbours)" \
      "$p50" "$(jq -r '.link_latency_us.p99' "$f")" "$(jq -r '.link_latency_us.samples' "$f")" \
      "$(ratio "$p50" "$pp50")" "$(ratio "$p50" "$ps50")"
  done
  printf '%-36s %6s %6s %8s\n' "ddsperf ping/pong, round trip / 2" "$pp50" "$pp99" "$ppn"
  printf '%-36s %6s %6s %8s\n' "ddsperf pub -> 2 sub -l, one way" "$ps50" "$ps99" "$psn"
  echo "(ddsperf: median of its per-second p50, largest per-second p99; receive thread:" \
       "$(jq -r '.dds_receive_thread' "$out"/launch/truck1.json) in convoyd, SCHED_OTHER in ddsperf)"
} | tee "$out/summary.txt"

# DDS Security on and off, each run alone on the machine.
for mode in security no-security; do
  flag=(); [ "$mode" = no-security ] && flag=(--no-security)
  "$launch" --trucks "$trucks" --duration "$seconds" --out "$out/launch-$mode" "${flag[@]}" > "$out/launch-$mode.txt" 2>&1 ||
    echo "$0: convoy-launch ($mode) failed, see $out/launch-$mode.txt" >&2
done
{
  echo
  echo "DDS Security (governance: discovery, liveliness and data encrypted), each run alone [us]"
  printf '%-36s %6s %6s %6s %8s\n' "" p50 p99 max samples
  for mode in security no-security; do
    for f in "$out/launch-$mode"/truck*.json; do
      printf '%-36s %6s %6s %6s %8s\n' "$mode: $(jq -r '"truck \(.truck)"' "$f")" "$(jq -r '.link_latency_us.p50' "$f")" \
        "$(jq -r '.link_latency_us.p99' "$f")" "$(jq -r '.link_latency_us.max | floor' "$f")" "$(jq -r '.link_latency_us.samples' "$f")"
    done
  done
} | tee -a "$out/summary.txt"
