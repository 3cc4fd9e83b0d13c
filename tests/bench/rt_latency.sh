#!/usr/bin/env bash
# Real-time latency benchmark (not a unit test: it measures, it does not pass or fail).
#
#   tests/bench/rt_latency.sh [SECONDS] [--no-stress]
#
# Runs, in the same window and under `stress-ng --cpu 2` (unless --no-stress):
#   * convoyd --hal mock --profile SECONDS (control task at 50 Hz, SCHED_FIFO 80, CPU 1)
#   * cyclictest at the same rate, priority and CPU (Debian's rt-tests), as the
#     machine's own yardstick for wake-up latency.
# Prints the control task's wake-up p50 / p99 / p99.9 / max beside cyclictest's, the
# p99.9 ratio (target <= 1.2) and the control task's missed deadlines (target 0).
# Everything lands in out/rt-latency/. Needs root (or CAP_SYS_NICE) for SCHED_FIFO.
set -euo pipefail
cd "$(dirname "$0")/../.."

seconds=60
stress=1
for a in "$@"; do
  case "$a" in
    --no-stress) stress=0 ;;
    ''|*[!0-9]*) echo "usage: $0 [SECONDS] [--no-stress]" >&2; exit 2 ;;
    *) seconds=$a ;;
  esac
done

convoyd=build/default/app/convoyd
for tool in cyclictest stress-ng jq; do
  command -v "$tool" >/dev/null || { echo "$0: $tool missing; run ./toolchain/setup.sh" >&2; exit 2; }
done
[ -x "$convoyd" ] || { echo "$0: $convoyd missing; build first (cmake --build --preset default)" >&2; exit 2; }

out=out/rt-latency
mkdir -p "$out"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT

if [ "$stress" = 1 ]; then
  stress-ng --cpu 2 --timeout "$((seconds + 15))s" --quiet &
  pids+=($!)
  sleep 2  # let the load settle before measuring
fi

"$convoyd" --hal mock --profile "$seconds" --profile-json "$out/convoyd.json" > "$out/convoyd.txt" 2> "$out/convoyd.err" &
convoyd_pid=$!
pids+=($convoyd_pid)
# Same rate (50 Hz), priority and CPU as the control task; -m locks memory like convoyd.
cyclictest -m -p 80 -a 1 -t 1 -i 20000 -D "${seconds}s" -q -h 20000 --histfile="$out/cyclictest.hist" \
  > "$out/cyclictest.txt" 2>&1
wait "$convoyd_pid"

# Percentiles of cyclictest's 1 us histogram, same rule as convoyd's: the lowest bucket
# whose cumulative count reaches ceil(q * n).
read -r c50 c99 c999 cn < <(awk '
  /^#/ { next } NF >= 2 { b[$1 + 0] = $2; n += $2; if ($1 + 0 > top) top = $1 + 0 }
  END {
    split("0.5 0.99 0.999", q, " ");
    for (i = 1; i <= 3; i++) {
      r = q[i] * n; t = (r == int(r)) ? r : int(r) + 1; c = 0; res[i] = "overflow";
      for (k = 0; k <= top; k++) { c += b[k]; if (c >= t) { res[i] = k; break } }
    }
    print res[1], res[2], res[3], n
  }' "$out/cyclictest.hist")
cmax=$(grep -h "Max Latencies" "$out/cyclictest.hist" "$out/cyclictest.txt" 2>/dev/null | head -1 | awk '{print $NF + 0}')
coverflow=$(grep -h "Histogram Overflows" "$out/cyclictest.hist" "$out/cyclictest.txt" 2>/dev/null | head -1 | awk '{print $NF + 0}')

ctl=$(jq -c '.tasks[] | select(.name == "control")' "$out/convoyd.json")
w50=$(jq -r '.wakeup_us.p50' <<<"$ctl")
w99=$(jq -r '.wakeup_us.p99' <<<"$ctl")
w999=$(jq -r '.wakeup_us.p99_9' <<<"$ctl")
wmax=$(jq -r '.wakeup_us.max' <<<"$ctl")
missed=$(jq -r '.missed_deadlines' <<<"$ctl")
count=$(jq -r '.activations' <<<"$ctl")
policy=$(jq -r '.policy' <<<"$ctl")
allocs=$(jq -r '.allocations_after_init' "$out/convoyd.json")
majflt=$(jq -r '.major_faults_after_init' "$out/convoyd.json")

ratio=$(awk -v a="$w999" -v b="$c999" 'BEGIN { if (b > 0) printf "%.2f", a / b; else print "n/a" }')
verdict_ratio=$(awk -v r="$ratio" 'BEGIN { print (r != "n/a" && r <= 1.2) ? "met" : "NOT met" }')
verdict_missed=$([ "$missed" = 0 ] && echo met || echo "NOT met")

{
  echo "wake-up latency [us], ${seconds} s, $( [ "$stress" = 1 ] && echo 'under stress-ng --cpu 2' || echo 'idle machine'), $(nproc) CPUs, $(uname -r)"
  printf '%-32s %6s %6s %6s %7s %9s\n' "" p50 p99 p99.9 max samples
  printf '%-32s %6s %6s %6s %7.0f %9s\n' "convoyd control ($policy 80)" "$w50" "$w99" "$w999" "$wmax" "$count"
  printf '%-32s %6s %6s %6s %7s %9s\n' "cyclictest (FIFO 80, 50 Hz)" "$c50" "$c99" "$c999" "$cmax" "$cn"
  echo "p99.9 ratio control / cyclictest: $ratio (target <= 1.2: $verdict_ratio)"
  echo "control missed deadlines: $missed (target 0: $verdict_missed); cyclictest histogram overflows: ${coverflow:-0}"
  echo "convoyd after init: $allocs heap allocations, $majflt major page faults"
} | tee "$out/summary.txt"
