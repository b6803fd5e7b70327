#!/usr/bin/env bash
# Runs a benchmark command and says whether the machine's cores were free
# while it ran: from /proc/stat before and after, the CPU time every process
# used, less the command's own (its rusage, children included), over the
# wall time and the cores. A speed-up measured on "free" cores is only
# meaningful if that foreign load stayed near zero.
#   bench/free_cores.sh build/bench/bench_sweep --benchmark_filter=BM_SweepCampaign
# Prints the command's output, then one line:
#   free_cores: 2 cores, 41.2 s wall; the command used 80.1 core-s; others 0.4 core-s (0.5 % of the cores); steal 0.0 core-s
# Exit status: the command's.
set -euo pipefail
if [ $# -eq 0 ]; then
  echo "usage: bench/free_cores.sh COMMAND [ARGS...]" >&2
  exit 2
fi
hz=$(getconf CLK_TCK)
cores=$(nproc)
# busy and steal jiffies over all cores: user nice system idle iowait irq softirq steal
read_stat() { awk '/^cpu /{print $2+$3+$4+$7+$8, $9}' /proc/stat; }
read -r busy0 steal0 < <(read_stat)
t0=$(date +%s.%N)
times=$(mktemp)
trap 'rm -f "$times"' EXIT
status=0
/usr/bin/time -o "$times" -f "%U %S" "$@" || status=$?
t1=$(date +%s.%N)
read -r busy1 steal1 < <(read_stat)
read -r user sys < <(tail -n 1 "$times")
awk -v b0="$busy0" -v b1="$busy1" -v s0="$steal0" -v s1="$steal1" -v hz="$hz" -v t0="$t0" -v t1="$t1" \
    -v u="$user" -v s="$sys" -v n="$cores" 'BEGIN {
  wall = t1 - t0; busy = (b1 - b0) / hz; own = u + s; other = busy - own; if (other < 0) other = 0;
  printf "free_cores: %d cores, %.1f s wall; the command used %.1f core-s; others %.1f core-s (%.1f %% of the cores); steal %.1f core-s\n",
         n, wall, own, other, 100 * other / (n * wall), (s1 - s0) / hz }'
exit "$status"
