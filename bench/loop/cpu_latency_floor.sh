#!/usr/bin/env bash
# What the CPU-latency request buys a wake-up, on its own: cyclictest's wake-up latency with its
# own PM QoS request (its default: /dev/cpu_dma_latency held at 0 us), with none (--laptop), and
# with none of its own while lvi_controller holds ours (common/loop/cpu_latency.h: lvi_controller
# --mode realtime over memq://, no plant, holds its request from start-up through its wait for a
# first state; nothing goes on any network). The three alternate, ROUNDS rounds, the order
# rotated each round. One JSON line per run, then a table (p50 / p99 / max, us, and the kernel's
# effective request while it ran, read from the device: -1 unreadable).
#
# Usage: bench/loop/cpu_latency_floor.sh [--rounds N] [--duration S] [--period-us US] [--build DIR]
#   --rounds N       rounds (default 3)
#   --duration S     seconds per cyclictest run, whole (default 6)
#   --period-us US   cyclictest -i (default 1000)
#   --build DIR      the build whose lvi_controller holds the request (default: $LVI_BUILD_DIR or ./build)
# Each run: cyclictest -m -p 80 -i PERIOD -D S -q -t 1 -h 400 [--laptop]. Needs root (SCHED_FIFO,
# the device). Takes about 3 x ROUNDS x S seconds.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
die() { echo "cpu_latency_floor.sh: $*" >&2; exit 2; }
rounds=3
duration=6
period_us=1000
build="${LVI_BUILD_DIR:-$root/build}"
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --rounds) [ $# -ge 2 ] || die "--rounds needs a value"; rounds="$2"; shift 2 ;;
    --duration) [ $# -ge 2 ] || die "--duration needs a value"; duration="$2"; shift 2 ;;
    --period-us) [ $# -ge 2 ] || die "--period-us needs a value"; period_us="$2"; shift 2 ;;
    --build) [ $# -ge 2 ] || die "--build needs a value"; build="$2"; shift 2 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "--rounds: expected a whole number >= 1, got '$rounds'"
[[ "$duration" =~ ^[1-9][0-9]*$ ]] || die "--duration: expected whole seconds >= 1, got '$duration'"
[[ "$period_us" =~ ^[1-9][0-9]*$ ]] || die "--period-us: expected a whole number of us, got '$period_us'"
ctl="$build/controller/main/lvi_controller"
[ -x "$ctl" ] || die "no lvi_controller in '$build'"
command -v cyclictest >/dev/null || die "cyclictest not found (Debian package rt-tests)"
[ "$(id -u)" -eq 0 ] || die "needs root (SCHED_FIFO, /dev/cpu_dma_latency)"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
effective() { python3 -c 'import struct; print(struct.unpack("i", open("/dev/cpu_dma_latency", "rb").read(4))[0])' 2>/dev/null || echo -1; }

run() {  # run VARIANT ROUND
  local variant="$1" extra=() hold=""
  [ "$variant" = cyclictest ] || extra=(--laptop)
  if [ "$variant" = laptop+lvi ]; then
    "$ctl" --mode realtime --lcm-url memq:// --insecure --quiet --startup-timeout "$((duration + 3))" >"$tmp/ctl.json" 2>/dev/null &
    hold=$!
    sleep 0.5  # its start-up: the scenario and the model loaded, the request taken
  fi
  cyclictest -m -p 80 -i "$period_us" -D "$duration" -q -t 1 -h 400 "${extra[@]}" >"$tmp/ct.txt" 2>&1 &
  local ct=$!
  sleep 1
  local eff; eff="$(effective)"
  wait "$ct" || die "cyclictest failed: $(tail -3 "$tmp/ct.txt")"
  [ -z "$hold" ] || { kill -TERM "$hold" 2>/dev/null || true; wait "$hold" 2>/dev/null || true; }
  python3 - "$tmp/ct.txt" "$variant" "$2" "$eff" "$(cut -d' ' -f1 /proc/loadavg)" <<'EOF'
import json, sys
path, variant, rnd, eff, load = sys.argv[1:]
hist, over, mx = {}, 0, None
for line in open(path):
    f = line.split()
    if line.startswith("# Histogram Overflows"): over = int(f[-1])
    elif line.startswith("# Max Latencies"): mx = int(f[-1])
    elif len(f) == 2 and f[0].isdigit(): hist[int(f[0])] = int(f[1])
n = sum(hist.values()) + over
def pct(p):
    acc = 0
    for us in sorted(hist):
        acc += hist[us]
        if acc >= p * n: return us
    return mx
print(json.dumps({"variant": variant, "round": int(rnd), "load": load, "samples": n, "p50_us": pct(0.5),
                  "p99_us": pct(0.99), "max_us": mx, "effective_request_us": int(eff)}))
EOF
}

variants=(cyclictest laptop laptop+lvi)
for ((r = 1; r <= rounds; r++)); do
  for ((i = 0; i < 3; i++)); do run "${variants[$(((i + r - 1) % 3))]}" "$r" >>"$tmp/runs.jsonl"; done
done
cat "$tmp/runs.jsonl"
python3 - "$tmp/runs.jsonl" <<'EOF'
import json, statistics, sys
runs = [json.loads(l) for l in open(sys.argv[1])]
print("| variant | round | load | p50 / p99 / max (us) | effective request (us) |", file=sys.stderr)
print("|---|---|---|---|---|", file=sys.stderr)
for d in sorted(runs, key=lambda d: (d["variant"], d["round"])):
    print("| %s | %d | %s | %s / %s / %s | %s |" % (d["variant"], d["round"], d["load"], d["p50_us"], d["p99_us"],
          d["max_us"], d["effective_request_us"]), file=sys.stderr)
for v in ("cyclictest", "laptop", "laptop+lvi"):
    s = [d for d in runs if d["variant"] == v]
    print("%-11s median p50 %s, median p99 %s" % (v, statistics.median(d["p50_us"] for d in s),
          statistics.median(d["p99_us"] for d in s)), file=sys.stderr)
EOF
