#!/usr/bin/env bash
# Opt-in soak: a 10-minute real-time run (tools/fault/soak.toml: the paper's line over 600 s) of
# lvi_logger + lvi_plant + lvi_controller through tools/launch.sh, inside a network namespace
# this script creates and deletes. Samples the resident memory (VmRSS) of each process every
# --sample seconds and reports: messages lost (from the logger's summary), the deadline-miss
# count, and each process's RSS growth after the first minute.
#
# Usage: tools/fault/soak.sh [--netns] [--build DIR] [--out DIR] [--scenario FILE] [--sample S]
#                            [--no-mlockall]
#   --netns is accepted for symmetry with launch.sh; the soak always runs in its own namespace.
#   The controller and the logger run with --mlockall (memory locked and resident from the
#   start, as a real-time deployment runs them); --no-mlockall runs them with pageable memory.
# Outputs in DIR: launch.log, rss.csv (t_s,process,pid,rss_kb), soak.json, and launch.sh's files.
# Needs root. Exit status: 0 when the run completed with zero messages lost and the resident
# memory of each of the three processes (plant, controller, logger; each must be sampled after
# the first minute) grew by at most 256 kB after the first minute and not at all in the second
# half of the run (soak.json "verdict" also says whether it was flat to the page); 1 otherwise;
# 2 bad usage. Per-mapping resident sizes (smaps-PROCESS-{60s,last}.txt) attribute any growth.
# The processes run SCHED_FIFO priority 20 (chrt) when allowed, as the fault tests do.
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=tools/netns.sh
source "$root/tools/netns.sh"
build="${LVI_BUILD_DIR:-$root/build}"; out=""; scenario="$here/soak.toml"; sample=5; lock=1
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --no-mlockall) lock=0; shift ;;
    --netns) shift ;;
    --build) build="${2:?--build needs a value}"; shift 2 ;;
    --out) out="${2:?--out needs a value}"; shift 2 ;;
    --scenario) scenario="${2:?--scenario needs a value}"; shift 2 ;;
    --sample) sample="${2:?--sample needs a value}"; shift 2 ;;
    *) echo "soak.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
lvi_netns_require_root || exit 2
[ -n "$out" ] || out="$build/runs/soak-$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$out"
ns="$(lvi_netns_unique_name)"
trap 'lvi_netns_delete "$ns"' EXIT
trap 'exit 130' INT TERM
lvi_netns_create "$ns" || exit 1
echo "soak.sh: namespace $ns, outputs in $out"
t0=$(date +%s)
rt=()
if chrt -f 20 true 2>/dev/null; then rt=(chrt -f 20); fi  # SCHED_FIFO, inherited by the three processes
lock_args=()
if [ "$lock" = 1 ]; then lock_args=(--controller-arg --mlockall --logger-arg --mlockall); fi
ip netns exec "$ns" "${rt[@]}" "$root/tools/launch.sh" --build "$build" --scenario "$scenario" --mode realtime \
  "${lock_args[@]}" --out "$out" --quiet --timeout 900 --lcm-url 'udpm://239.255.76.67:7667?ttl=0' >"$out/launch.log" 2>&1 &
lpid=$!
echo "t_s,process,pid,rss_kb" >"$out/rss.csv"
while kill -0 "$lpid" 2>/dev/null; do
  t=$(( $(date +%s) - t0 ))
  for p in $(ip netns pids "$ns" 2>/dev/null); do
    c="$(cat /proc/"$p"/comm 2>/dev/null)" || continue
    case "$c" in lvi_plant|lvi_controller|lvi_logger)
      r="$(awk '/^VmRSS:/{print $2}' /proc/"$p"/status 2>/dev/null)"
      [ -n "$r" ] && echo "$t,$c,$p,$r" >>"$out/rss.csv"
      # Resident size per mapping, at the first sample after 60 s and at the latest one, so
      # that any growth can be attributed (heap, a thread stack, LCM's receive ring, ...).
      m="$(awk '/^[0-9a-f]+-[0-9a-f]+ /{r=$1; n=$6} /^Rss:/{print r, $2, n}' /proc/"$p"/smaps 2>/dev/null)"
      if [ -n "$m" ]; then
        if [ "$t" -ge 60 ] && [ ! -e "$out/smaps-$c-60s.txt" ]; then echo "$m" >"$out/smaps-$c-60s.txt"; fi
        echo "$m" >"$out/smaps-$c-last.txt"
      fi ;;
    esac
  done
  sleep "$sample"
done
rc=0; wait "$lpid" || rc=$?
python3 - "$out" "$rc" <<'PY'
import csv, json, sys
out, rc = sys.argv[1], int(sys.argv[2])
rows = list(csv.DictReader(open(f"{out}/rss.csv")))
rss = {}
for r in rows:
    rss.setdefault(r["process"], []).append((int(r["t_s"]), int(r["rss_kb"])))
growth = {}
def mappings(path):
    m = {}
    try:
        for line in open(path):
            f = line.split()
            if len(f) >= 2:
                m[f[0]] = (int(f[1]), f[2] if len(f) > 2 else "[anon]")
    except OSError:
        pass
    return m
for p, v in rss.items():
    at60 = [(t, kb) for t, kb in v if t >= 60]
    half = at60[len(at60) // 2][0] if at60 else None  # the second half of the samples after 60 s
    late = [kb for t, kb in at60 if t >= half] if at60 else []
    a, b = mappings(f"{out}/smaps-{p}-60s.txt"), mappings(f"{out}/smaps-{p}-last.txt")
    grew = []
    for rng, (kb, name) in b.items():
        lo, hi = (int(x, 16) for x in rng.split("-"))
        before = a.get(rng, (0, name))[0]
        if kb != before:
            grew.append({"mapping": rng, "name": name, "size_kb": (hi - lo) // 1024, "rss_kb_60s": before, "rss_kb_last": kb})
    growth[p] = {"rss_kb_at_60s": at60[0][1] if at60 else None,
                 "rss_kb_max_after_60s": max(kb for _, kb in at60) if at60 else None,
                 "rss_kb_last": v[-1][1],
                 "growth_kb_after_60s": (max(kb for _, kb in at60) - at60[0][1]) if at60 else None,
                 "growth_kb_second_half": (max(late) - late[0]) if late else None,
                 "second_half_from_s": half,
                 "mappings_changed_after_60s": grew,
                 "samples": len(v)}
s = {}
try:
    s = json.load(open(f"{out}/summary.json"))
except (OSError, ValueError):
    pass
# The controller prints its summary as one JSON line on stdout (controller.log).
ctl = {}
try:
    for line in open(f"{out}/controller.log", errors="replace"):
        if line.startswith("{") and '"exit"' in line:
            ctl = json.loads(line)
except (OSError, ValueError):
    pass
res = {"launch_exit": rc, "completed": s.get("completed"), "duration_s": s.get("duration_s"),
       "ticks": s.get("ticks"), "messages_lost": s.get("messages_lost"),
       "statuses_lost": s.get("messages", {}).get("statuses_lost"),
       "deadline_misses": s.get("deadline_misses"), "ee_error_max_m": s.get("ee_error_max_m"),
       "limit_violations": s.get("limit_violations"), "timing_us": s.get("timing_us"),
       "period_jitter_us": s.get("period_jitter_us"),
       "controller": {k: ctl.get(k) for k in ("exit", "ticks", "deadline_misses", "overruns", "stale_ticks",
                                              "tick_us", "latency_us", "wake_late_us", "fifo", "mlockall")},
       "rss": growth}
json.dump(res, open(f"{out}/soak.json", "w"), indent=1)
print(json.dumps(res, indent=1))
# Verdict. Strict: no resident growth at all after 60 s. Bounded: at most BOUND_KB after 60 s
# and none in the second half of the run. BOUND_KB covers LCM's receive ring (lcm_udpm.c:
# LCM_RINGBUF_SIZE = 200 kB, malloc'd, touched only as deep as the longest receive backlog,
# because it restarts at offset 0 whenever it empties): a backlog after a host stall touches a
# few more of its pages once. A leak (the 12-20 MB of sample vectors before) fails both.
BOUND_KB = 256
procs = ("lvi_plant", "lvi_controller", "lvi_logger")
strict = [p for p in procs if growth.get(p, {}).get("growth_kb_after_60s") != 0]
bounded = [p for p in procs
           if growth.get(p, {}).get("growth_kb_after_60s") is None
           or growth[p]["growth_kb_after_60s"] > BOUND_KB or growth[p].get("growth_kb_second_half") != 0]
res["verdict"] = {"ok": rc == 0 and s.get("messages_lost") == 0 and not bounded,
                  "rss_flat_strict": not strict, "grew_at_all_after_60s": strict,
                  "bound_kb": BOUND_KB, "grew_beyond_bound_or_in_second_half_or_unsampled": bounded}
json.dump(res, open(f"{out}/soak.json", "w"), indent=1)
ok = res["verdict"]["ok"]
print("soak.sh: verdict", json.dumps(res["verdict"]))
sys.exit(0 if ok else 1)
PY
