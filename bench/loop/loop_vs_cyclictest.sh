#!/usr/bin/env bash
# The controller loop against cyclictest, same machine, same run of this script, same period and
# duration: cyclictest (rt-tests) first, then the three processes (lvi_logger, lvi_plant,
# lvi_controller) through tools/launch.sh --netns --mode realtime (SCHED_FIFO, mlockall and CPU
# pinning as launch.sh sets them). Prints one JSON object: both sides, the loop's hop breakdown
# (the controller summary's hops_us: every hop's p50, p99 and max from the messages'
# CLOCK_MONOTONIC stamps), their ratios, and the loop's goals (docs/CONTROLLER.md) with pass/fail;
# a table of the hops beside cyclictest's wake-up latency on stderr.
#
# Usage: bench/loop/loop_vs_cyclictest.sh [options]
#   --period-us US    period, us (default 1000 = 1 kHz; 250 = 4 kHz)
#   --duration S      seconds of task time, and cyclictest for as long (default 10.5)
#   --scheme NAME     scheme (default: the scenario's)
#   --scenario FILE   scenario TOML (default scenarios/paper.toml; its duration is replaced)
#   --spin-us US      lvi_controller --spin-us US: from each release poll for the state without
#                     sleeping for US (default 150; 0: sleep in ppoll, lvi_controller's default)
#   --plant-spin-us US  lvi_plant --spin-us US: the plant's timer sleep ends US before each step
#                     is due and it polls the clock for the rest (default: the smaller of 100 us
#                     and a fifth of the period, so 100 at 1 kHz and 50 at 4 kHz; 0: sleep to the
#                     step, lvi_plant's default)
#   --warm            lvi_controller --warm: at each release, before the state comes, rebuild the
#                     scheme's QP on the newest state and run the tick's wire code (verify +
#                     decode, encode + sign) on copies, so that the tick finds its memory cached
#                     (not passed unless given: a build without the option)
#                     (lvi_controller's real-time default since --no-warm exists; --warm is
#                     for a build where it is not)
#   --no-warm         lvi_controller --no-warm: no warm-up (not passed unless given)
#   --warm-qp-only    lvi_controller --warm-qp-only (the QP alone, as before)
#   --plant-pageable  launch.sh --plant-pageable: lvi_plant without --mlockall (launch.sh passes
#                     it in real time where the build's lvi_plant has it)
#   --no-cpu-latency-request  launch.sh --no-cpu-latency-request: neither lvi_controller nor
#                     lvi_plant holds the kernel's PM QoS CPU-latency request (by default, where
#                     the build has it, both hold 0 us on /dev/cpu_dma_latency through the run, as
#                     cyclictest does through its own: "cpu_latency_request_us" in the output)
#   --spacing MODE    lvi_controller --spacing MODE (release, its default: a tick starts half a
#                     period after the one before or at its release if that comes first;
#                     half-period: never within half a period); not passed unless given
#   --reanchor MODE   lvi_controller --reanchor MODE (periods, its default: a state more than half
#                     a period off the grid moves it by whole periods; arrival: onto the arrival,
#                     the behaviour before); not passed unless given (a build without the option)
#   --logger-cpu WHERE  plant: lvi_logger pinned to the plant's CPU (launch.sh --logger-cpu),
#                     off the controller's; any: not pinned (default: any)
#   --one-port        one UDP port for every channel (split=0, LCM's own layout); the default is
#                     split=1: the commands on PORT+1, so no process is queued its own messages
#                     (common/transport/udpm_bus.h)
#   --build DIR       build directory (default: $LVI_BUILD_DIR or ./build)
#   --out DIR         where the run and cyclictest's histogram go (default: a temporary directory)
#   -h, --help        this text
# Needs root (network namespace; SCHED_FIFO for both sides). cyclictest runs as
#   cyclictest -m -p 80 -t 2 -a PLANT_CPU,CPU -i PERIOD -l LOOPS -h HMAX -q
# one thread on the CPU the controller is pinned to (the last one: the goals' reference) and one
# on the plant's. Its "wake-ups later than the period" are the samples with latency > PERIOD; the
# loop's counterpart is deadline_misses (which counts periods: its "periods_lost" is
# the sum of floor(latency / PERIOD) over its samples). The loop's latency is hops_us.latency:
# the state handed over by the plant -> the command handed to the kernel (sendmsg returned),
# CLOCK_MONOTONIC on this one host. A build whose lvi_plant has no --spin-us (main before it):
# --plant-spin-us 0.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
usage() { sed -n '2,57p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "loop_vs_cyclictest.sh: $*" >&2; exit 2; }

period_us=1000
duration=10.5
scheme=""
spin_us=150
plant_spin_us=""
reanchor=""
spacing=""
warm=0
warm_qp_only=0
no_warm=0
plant_pageable=0
cpu_latency=1
logger_cpu=any
split=1
scenario="$root/scenarios/paper.toml"
build="${LVI_BUILD_DIR:-$root/build}"
out=""
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --period-us) [ $# -ge 2 ] || die "--period-us needs a value"; period_us="$2"; shift 2 ;;
    --duration) [ $# -ge 2 ] || die "--duration needs a value"; duration="$2"; shift 2 ;;
    --scheme) [ $# -ge 2 ] || die "--scheme needs a value"; scheme="$2"; shift 2 ;;
    --spin-us) [ $# -ge 2 ] || die "--spin-us needs a value"; spin_us="$2"; shift 2 ;;
    --plant-spin-us) [ $# -ge 2 ] || die "--plant-spin-us needs a value"; plant_spin_us="$2"; shift 2 ;;
    --reanchor) [ $# -ge 2 ] || die "--reanchor needs a value"; reanchor="$2"; shift 2 ;;
    --logger-cpu) [ $# -ge 2 ] || die "--logger-cpu needs a value"; logger_cpu="$2"; shift 2 ;;
    --one-port) split=0; shift ;;
    --warm) warm=1; shift ;;
    --warm-qp-only) warm_qp_only=1; shift ;;
    --no-warm) no_warm=1; shift ;;
    --plant-pageable) plant_pageable=1; shift ;;
    --no-cpu-latency-request) cpu_latency=0; shift ;;
    --spacing) [ $# -ge 2 ] || die "--spacing needs a value"; spacing="$2"; shift 2 ;;
    --scenario) [ $# -ge 2 ] || die "--scenario needs a value"; scenario="$2"; shift 2 ;;
    --build) [ $# -ge 2 ] || die "--build needs a value"; build="$2"; shift 2 ;;
    --out) [ $# -ge 2 ] || die "--out needs a value"; out="$2"; shift 2 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ "$period_us" =~ ^[0-9]+$ ]] && [ "$period_us" -ge 100 ] && [ "$period_us" -le 1000000 ] ||
  die "--period-us: expected a whole number of us in [100, 1000000], got '$period_us'"
[[ "$duration" =~ ^[0-9]+([.][0-9]+)?$ ]] || die "--duration: expected seconds, got '$duration'"
[ -f "$scenario" ] || die "--scenario: no such file '$scenario'"
[[ "$spin_us" =~ ^[0-9]+$ ]] || die "--spin-us: expected a whole number of us, got '$spin_us'"
if [ -z "$plant_spin_us" ]; then plant_spin_us=$(( period_us / 5 < 100 ? period_us / 5 : 100 )); fi
[[ "$plant_spin_us" =~ ^[0-9]+$ ]] || die "--plant-spin-us: expected a whole number of us, got '$plant_spin_us'"
[ -z "$reanchor" ] || [ "$reanchor" = periods ] || [ "$reanchor" = arrival ] ||
  die "--reanchor: expected periods or arrival, got '$reanchor'"
[ -z "$spacing" ] || [ "$spacing" = release ] || [ "$spacing" = half-period ] ||
  die "--spacing: expected release or half-period, got '$spacing'"
[ "$logger_cpu" = plant ] || [ "$logger_cpu" = any ] || die "--logger-cpu: expected plant or any, got '$logger_cpu'"
command -v cyclictest >/dev/null || die "cyclictest not found (Debian package rt-tests)"
[ "$(id -u)" -eq 0 ] || die "needs root (network namespace, SCHED_FIFO)"
if [ -z "$out" ]; then out="$(mktemp -d /tmp/loop_vs_cyclictest.XXXXXX)"; fi
mkdir -p "$out"

rate="$(awk -v p="$period_us" 'BEGIN { printf "%.6g", 1e6 / p }')"
loops="$(awk -v d="$duration" -v p="$period_us" 'BEGIN { printf "%d", d * 1e6 / p + 0.5 }')"
cpu=$(( $(nproc) - 1 ))
hmax=$(( period_us * 20 ))
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"

# One cyclictest thread on the plant's CPU (launch.sh: the one before the last) and one on the
# controller's: the loop's states come from the first, its ticks run on the second.
plant_cpu=$(( cpu > 0 ? cpu - 1 : 0 ))
echo "loop_vs_cyclictest.sh: cyclictest -m -p 80 -t 2 -a $plant_cpu,$cpu -i $period_us -l $loops (${duration} s)" >&2
cyclictest -m -p 80 -t 2 -a "$plant_cpu,$cpu" -i "$period_us" -l "$loops" -h "$hmax" -q > "$out/cyclictest.txt" 2>&1 ||
  die "cyclictest failed (see $out/cyclictest.txt)"

# The scenario with the same duration (the hold is set to 0: task time = duration).
sc="$out/scenario.toml"
sed -e "s/^duration *=.*/duration = $duration/" -e "s/^hold *=.*/hold = 0.0/" "$scenario" > "$sc"
echo "loop_vs_cyclictest.sh: tools/launch.sh --netns --mode realtime --rate $rate (${duration} s, split=$split)" >&2
url="udpm://239.255.76.67:7667?ttl=0"
[ "$split" -eq 1 ] && url="$url&split=1"
args=(--netns --mode realtime --rate "$rate" --scenario "$sc" --out "$out/run" --quiet --lcm-url "$url")
[ -n "$scheme" ] && args+=(--scheme "$scheme")
[ "$spin_us" -gt 0 ] && args+=(--controller-arg --spin-us --controller-arg "$spin_us")
[ "$plant_spin_us" -gt 0 ] && args+=(--plant-arg --spin-us --plant-arg "$plant_spin_us")
[ -n "$reanchor" ] && args+=(--controller-arg --reanchor --controller-arg "$reanchor")
[ "$warm" -eq 1 ] && args+=(--controller-arg --warm)
[ "$warm_qp_only" -eq 1 ] && args+=(--controller-arg --warm-qp-only)
[ "$no_warm" -eq 1 ] && args+=(--controller-arg --no-warm)
[ "$plant_pageable" -eq 1 ] && args+=(--plant-pageable)
[ "$cpu_latency" -eq 0 ] && args+=(--no-cpu-latency-request)
[ -n "$spacing" ] && args+=(--controller-arg --spacing --controller-arg "$spacing")
[ "$logger_cpu" = plant ] && args+=(--logger-cpu "$plant_cpu")
launch_rc=0
"$root/tools/launch.sh" "${args[@]}" --build "$build" > "$out/launch.log" 2>&1 || launch_rc=$?
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"

python3 - "$out" "$period_us" "$rate" "$duration" "$launch_rc" "$load_before" "$load_after" "$spin_us" "$split" "$hmax" "$plant_spin_us" "$logger_cpu" "$cpu_latency" <<'EOF'
import json, sys
out, period, rate, duration, launch_rc, load_before, load_after, spin_us, split, hmax_us, plant_spin_us, logger_cpu, cpu_latency = sys.argv[1:]
period, hmax_us = int(period), int(hmax_us)

# cyclictest -h: "NNNNNN C0 C1" lines per us bucket (one column per thread: the plant's CPU, then
# the controller's), then "# Histogram Overflows: N0 N1" and "# Max Latencies: M0 M1".
def cyclic(col):
    hist, overflow, maxlat = {}, 0, None
    for line in open(out + "/cyclictest.txt"):
        if line.startswith("#"):
            f = line.split(":")
            if "Histogram Overflows" in line:
                overflow = int(f[1].split()[col])
            if "Max Latencies" in line:
                maxlat = int(f[1].split()[col])
            continue
        f = line.split()
        if len(f) >= 2 + col and f[0].isdigit():
            hist[int(f[0])] = int(f[1 + col])
    n = sum(hist.values()) + overflow
    def pct(p):
        want, acc = p * n, 0
        for us in sorted(hist):
            acc += hist[us]
            if acc >= want:
                return us
        return maxlat
    late = sum(c for us, c in hist.items() if us > period) + overflow
    # The whole periods its late wake-ups lost (a wake-up late by L lost floor(L / period); an
    # overflow, past HMAX = 20 periods, at least 20): the unit of the loop's deadline_misses,
    # which counts every period a stall cost, where a late wake-up is one event however long.
    lost = sum(c * (us // period) for us, c in hist.items()) + overflow * (hmax_us // period)
    return {"samples": n, "p50_us": pct(0.5), "p99_us": pct(0.99), "max_us": maxlat,
            "wakeups_later_than_period": late, "periods_lost": lost}
cyc_plant = cyclic(0)
cyc = cyclic(1)  # the controller's CPU: the goals' reference
late = cyc["wakeups_later_than_period"]

summary = None
try:
    for line in open(out + "/run/controller.log"):
        line = line.strip()
        if line.startswith("{"):
            summary = json.loads(line)
except OSError:
    pass
if summary is None:
    print(json.dumps({"error": "no controller summary", "launch_rc": int(launch_rc), "out": out}))
    sys.exit(1)
hops = summary.get("hops_us")
if hops is None:
    print(json.dumps({"error": "the controller summary has no hops_us (an older build?)", "out": out}))
    sys.exit(1)
if summary["exit"] != "completed" or hops["chains"] == 0:
    print(json.dumps({"error": "the loop did not run (exit %s, %d chains)" % (summary["exit"], hops["chains"]),
                      "launch_rc": int(launch_rc), "out": out}))
    sys.exit(1)
lat, work, tick = hops["latency"], hops["tick_work"], summary["tick_us"]
late_goal = late + 2
loop = {"exit": summary["exit"], "ticks": summary["ticks"], "chains": hops["chains"],
        "incomplete": hops["incomplete"], "out_of_order": hops["out_of_order"],
        "latency_p50_us": lat["p50"], "latency_p99_us": lat["p99"], "latency_max_us": lat["max"],
        "tick_work_p50_us": work["p50"], "tick_work_p99_us": work["p99"],
        "command_send_p99_us": hops["command_send"]["p99"],
        "latency_wall_p50_us": summary["latency_us"]["p50"], "latency_wall_p99_us": summary["latency_us"]["p99"],
        "tick_p50_us": tick["p50"], "tick_p99_us": tick["p99"], "deadline_misses": summary["deadline_misses"],
        "overruns": summary["overruns"], "misses_overrun": summary.get("misses_overrun"),
        "misses_late_state": summary.get("misses_late_state"), "stale_ticks": summary["stale_ticks"],
        "states_woken": summary.get("states_woken"), "grid_reanchors": summary.get("grid_reanchors"),
        "reanchor": summary.get("reanchor"), "grid_phase_moves": summary.get("grid_phase_moves"),
        "warm_ups": summary.get("warm_ups"), "warm_wire_ups": summary.get("warm_wire_ups"),
        "spacing": summary.get("spacing"), "page_faults": summary.get("page_faults"),
        "fifo": summary["fifo"], "mlockall": summary["mlockall"], "cpu_pinned": summary["cpu_pinned"],
        "cpu_latency_request_us": summary.get("cpu_latency_request_us"),  # None: a build without it
        "loop_cpu_share": (summary["loop_cpu_s"] / summary["loop_wall_s"]) if summary.get("loop_wall_s") else None}
plant = None
try:
    for line in open(out + "/run/plant.log"):
        line = line.strip()
        if line.startswith("{"):
            plant = json.loads(line)
except OSError:
    pass
if plant is not None:
    loop["plant_late_cycles"] = plant.get("late_cycles")
    loop["plant_mlockall"] = plant.get("mlockall")  # an older lvi_plant has neither key
    loop["plant_page_faults"] = plant.get("page_faults")
    loop["plant_cpu_latency_request_us"] = plant.get("cpu_latency_request_us")
    loop["plant_missing_commands"] = plant.get("missing_commands")
    if plant.get("cpu_seconds") is not None and plant.get("wall_seconds"):
        loop["plant_cpu_share"] = plant["cpu_seconds"] / plant["wall_seconds"]
    for k in ("wake_late_us", "step_us", "state_late_us"):  # an older lvi_plant has none
        if k in plant:
            loop["plant_" + k] = plant[k]
try:
    loop["logger_kernel_dropped"] = json.load(open(out + "/run/summary.json"))["transport"]["kernel_dropped"]
except (OSError, KeyError, ValueError):
    loop["logger_kernel_dropped"] = None
ratio = lambda a, b: (a / b) if b else None
goals = {
    "latency_p50_le_cyclictest_p50_plus_20us": lat["p50"] <= cyc["p50_us"] + 20,
    "latency_p99_le_cyclictest_p99_plus_40us": lat["p99"] <= cyc["p99_us"] + 40,
    "tick_work_p99_le_20us": work["p99"] <= 20,
    "misses_le_cyclictest_late_wakeups_plus_2": summary["deadline_misses"] <= late_goal,
}
res = {"period_us": period, "rate_hz": float(rate), "duration_s": float(duration), "spin_us": int(spin_us),
       "plant_spin_us": int(plant_spin_us), "logger_cpu": logger_cpu,
       "cpu_latency_request": int(cpu_latency),
       "split": int(split),
       "scenario": summary.get("scenario", ""), "scheme": summary["scheme"],
       "load_before": load_before, "load_after": load_after, "launch_rc": int(launch_rc),
       "cyclictest": cyc, "cyclictest_plant_cpu": cyc_plant, "loop": loop, "hops_us": hops,
       "ratios": {"latency_p50_over_cyclictest_p50": ratio(lat["p50"], cyc["p50_us"]),
                  "latency_p99_over_cyclictest_p99": ratio(lat["p99"], cyc["p99_us"]),
                  "misses_over_cyclictest_late": ratio(summary["deadline_misses"], late)},
       "goals": goals,
       # The misses beside cyclictest's late wake-ups on each CPU (the goal counts the controller's
       # only; the loop is two processes on two CPUs: a late state is the plant CPU's).
       "misses_breakdown": {"deadline_misses": summary["deadline_misses"],
                            "misses_overrun": summary.get("misses_overrun"),
                            "misses_late_state": summary.get("misses_late_state"),
                            "cyclictest_late_controller_cpu": late,
                            "cyclictest_late_plant_cpu": cyc_plant["wakeups_later_than_period"],
                            "cyclictest_late_both_cpus": late + cyc_plant["wakeups_later_than_period"]},
       "out": out}
print(json.dumps(res))
err = sys.stderr
print("load %s -> %s; %d chains (%d incomplete, %d out of order)" % (load_before, load_after, hops["chains"],
      hops["incomplete"], hops["out_of_order"]), file=err)
print("%-44s %9s %9s %9s" % ("us", "p50", "p99", "max"), file=err)
print("%-44s %9s %9s %9s" % ("cyclictest wake-up latency, controller CPU", cyc["p50_us"], cyc["p99_us"], cyc["max_us"]), file=err)
print("%-44s %9s %9s %9s" % ("cyclictest wake-up latency, plant CPU", cyc_plant["p50_us"], cyc_plant["p99_us"], cyc_plant["max_us"]), file=err)
names = ["state_fill", "state_transit", "verify_decode", "release_wait", "step", "sign",
         "command_transit", "plant_hold"]
for k in names + ["command_send", "state_send", "tick_work", "latency", "round", "transit_both_ways"]:
    h = hops[k]
    print("%-44s %9.1f %9.1f %9.1f" % (("  " if k in names else "") + k, h["p50"], h["p99"], h["max"]), file=err)
    if k == "state_transit":
        # Split at the kernel's receive stamp (an older build has no such keys).
        for sub in ("state_queue", "state_pickup", "state_pickup_woken"):
            if sub in hops:
                g = hops[sub]
                print("%-44s %9.1f %9.1f %9.1f  (n %d)" % ("    " + sub, g["p50"], g["p99"], g["max"], g["count"]), file=err)
print("cyclictest periods lost (sum of floor(latency / period)): controller CPU %d, plant CPU %d" %
      (cyc["periods_lost"], cyc_plant["periods_lost"]), file=err)
print("late wake-ups > period: controller CPU %d, plant CPU %d; deadline misses %d (overrun %d, late state %d), "
      "stale ticks %d, plant late cycles %s" % (late, cyc_plant["wakeups_later_than_period"], summary["deadline_misses"],
      summary.get("misses_overrun", -1), summary.get("misses_late_state", -1), summary["stale_ticks"],
      loop.get("plant_late_cycles")), file=err)
print("misses beside cyclictest: overrun %s vs controller CPU late %d; late state %s vs plant CPU late %d; "
      "total %d vs both CPUs %d" % (summary.get("misses_overrun"), late, summary.get("misses_late_state"),
      cyc_plant["wakeups_later_than_period"], summary["deadline_misses"], late + cyc_plant["wakeups_later_than_period"]),
      file=err)
pf = lambda d: "%d minor / %d major" % (d["minor"], d["major"]) if d else "-"
print("CPU-latency request held, us (-1: none; None: a build without it): controller %s, plant %s" % (
      loop["cpu_latency_request_us"], loop.get("plant_cpu_latency_request_us")), file=err)
print("page faults in the loop: controller %s (mlockall %s), plant %s (mlockall %s)" % (
      pf(summary.get("page_faults")), summary["mlockall"], pf(loop.get("plant_page_faults")),
      loop.get("plant_mlockall")), file=err)
if loop["loop_cpu_share"] is not None:
    print("controller loop thread: %.1f %% of its CPU (spin-us %s)" % (100 * loop["loop_cpu_share"], spin_us), file=err)
if loop.get("plant_cpu_share") is not None:
    print("plant loop thread: %.1f %% of its CPU (spin-us %s)" % (100 * loop["plant_cpu_share"], plant_spin_us), file=err)
if "plant_step_us" in loop:
    print("plant, us (p50 / p99 / max): wake-up after due %s, physics step %s, state late at publish %s" % tuple(
        "%.1f / %.1f / %.1f" % (loop[k]["p50"], loop[k]["p99"], loop[k]["max"])
        for k in ("plant_wake_late_us", "plant_step_us", "plant_state_late_us")), file=err)
print("logger: %s datagrams dropped by the kernel (logger %s)" % (loop["logger_kernel_dropped"],
      "on the plant's CPU" if logger_cpu == "plant" else "not pinned"), file=err)
woken = summary.get("states_woken")
if woken is not None:
    print("new states that woke the controller: %d before its spin window opened, %d after it closed; "
          "grid re-anchored %d times (%s onto the arrival, reanchor %s)" % (
              woken["before_window"], woken["after_window"], summary.get("grid_reanchors", -1),
              summary.get("grid_phase_moves", "all"), summary.get("reanchor", "arrival")), file=err)
print("goals: " + ", ".join("%s=%s" % (k, "pass" if v else "MISS") for k, v in goals.items()), file=err)
EOF
