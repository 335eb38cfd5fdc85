#!/usr/bin/env bash
# Runs one scripted fault against lvi_plant + lvi_controller + lvi_logger in real time, inside
# a network namespace this script creates and deletes (also on failure or Ctrl-C), and writes
# every figure the fault tests assert on into --out DIR.
#
# Usage: tools/fault/fault_run.sh --fault NAME --out DIR [options]
#   --fault NAME     none | kill-controller | kill-plant | drop | impostor | bad-commands |
#                    bad-states | past-limit | hostile | keyless-controller | wire-attack
#                    (hostile: lvi_fault hostile, a keyless publisher of garbage, forgeries and
#                    replays, for --hostile-duration s from 2 s on; keyless-controller: a
#                    second lvi_controller started by mistake with --insecure at 2 s;
#                    replay-resume: kill-controller, and from the kill on a recorder without
#                    the key (lvi_fault replay) republishes this run's genuine states seq
#                    --replay-seqs from the logger's event log at --replay-rate copies per ms
#                    until the resumed controller ends; replay-run: a recording of an earlier
#                    run (--replay-log, with that run's key: --key-file) republished at its
#                    recorded pace from just before the controller starts)
#   --out DIR        outputs (created)
#   --build DIR      build directory with the binaries (default: $LVI_BUILD_DIR or ./build)
#   --scenario FILE  scenario (default: scenarios/paper.toml; past-limit uses its own)
#   --drop P         drop probability of the drop fault, each direction (default 0.05)
#   --seed S         relay seed (default 1)
#   --kill-at S      s after the controller starts: kill -9 (controller or plant) (default 4)
#   --restart-after S  kill-controller: restart this long after the kill (default 1)
#   --timeout S      wall-time bound of the whole run (default 60)
#   --hostile-duration S  hostile: seconds of hostile traffic (default 5)
#   --hostile-rate HZ     hostile: messages per second (default 2000)
#   --hostile-flood       hostile: only random command-sized bytes (the flood of docs/SECURITY.md)
#   --hostile-start S     hostile: seconds after the controller starts (default 2)
#   --wire-attack SPEC    wire-attack (repeatable): one `lvi_fault wire-attack` process per SPEC,
#                    "KINDS:CHANNEL:RATE" (e.g. big:LVI_STATE:10000), all started together
#                    --hostile-start s after the controller, for --hostile-duration s; the
#                    resident set (VmRSS, kB) of the plant, controller and logger is sampled
#                    right before they start and right after they end (fault.json rss_kb)
#   --replay-seqs A,B   replay-resume: the recorded state seqs replayed (default 0,300)
#   --replay-rate R     replay-resume: copies per ms (default 20)
#   --replay-log FILE   replay-run: the earlier run's events.lcmlog
#   --key-file FILE     use this key instead of a fresh one (a key reused across runs: replay-run)
#   --no-rt          do not run the processes SCHED_FIFO (chrt -f 20, the default when allowed)
#   -h, --help       this text
#
# Every process gets the run's key (DIR/lvi.key, made fresh); the injectors that play a
# stranger (impostor, hostile, the keyless controller) run without it.
# Outputs in DIR: NAME.out / NAME.err of every process (plant.out ends with its counters JSON,
# controller*.out with the controller's summary JSON), summary.json / events.lcmlog /
# ticks.csv of the logger, analyze.json (lvi_fault analyze of the event log) and fault.json
# (what the script did and measured: kill times, exit statuses, reaction times).
# Needs root (network namespaces). Exit status: 0 when the run went through (the tests decide
# pass/fail from the outputs), 1 when a process could not be started, 2 on bad usage.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=tools/netns.sh
source "$root/tools/netns.sh"
# shellcheck source=tools/scenario_settings.sh
source "$root/tools/scenario_settings.sh"

usage() { sed -n '2,49p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die_usage() { echo "fault_run.sh: $*" >&2; exit 2; }

fault=""; out=""; build="${LVI_BUILD_DIR:-$root/build}"; scenario=""
drop=0.05; seed=1; use_rt=1; kill_at=4; restart_after=1; timeout_s=60
hostile_duration=5; hostile_rate=2000; hostile_flood=(); hostile_start=2; wire_specs=()
replay_seqs="0,300"; replay_rate=20; replay_log=""; given_key=""
need_value() { [ $# -ge 2 ] && [ -n "$2" ] || die_usage "$1 needs a value (see --help)"; }
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --fault) need_value "$@"; fault="$2"; shift 2 ;;
    --out) need_value "$@"; out="$2"; shift 2 ;;
    --build) need_value "$@"; build="$2"; shift 2 ;;
    --scenario) need_value "$@"; scenario="$2"; shift 2 ;;
    --drop) need_value "$@"; drop="$2"; shift 2 ;;
    --seed) need_value "$@"; seed="$2"; shift 2 ;;
    --kill-at) need_value "$@"; kill_at="$2"; shift 2 ;;
    --restart-after) need_value "$@"; restart_after="$2"; shift 2 ;;
    --timeout) need_value "$@"; timeout_s="$2"; shift 2 ;;
    --hostile-duration) need_value "$@"; hostile_duration="$2"; shift 2 ;;
    --hostile-rate) need_value "$@"; hostile_rate="$2"; shift 2 ;;
    --hostile-flood) hostile_flood=(--flood); shift ;;
    --hostile-start) need_value "$@"; hostile_start="$2"; shift 2 ;;
    --wire-attack) need_value "$@"; wire_specs+=("$2"); shift 2 ;;
    --replay-seqs) need_value "$@"; replay_seqs="$2"; shift 2 ;;
    --replay-rate) need_value "$@"; replay_rate="$2"; shift 2 ;;
    --replay-log) need_value "$@"; replay_log="$2"; shift 2 ;;
    --key-file) need_value "$@"; given_key="$2"; shift 2 ;;
    --no-rt) use_rt=0; shift ;;
    *) die_usage "unknown option '$1' (see --help)" ;;
  esac
done
case "$fault" in
  none|kill-controller|kill-plant|drop|impostor|bad-commands|bad-states|past-limit|hostile|keyless-controller|wire-attack|replay-resume|replay-run) ;;
  "") die_usage "--fault is required (see --help)" ;;
  *) die_usage "--fault: unknown fault '$fault' (see --help)" ;;
esac
[ -n "$out" ] || die_usage "--out is required"
if [ "$fault" = replay-run ]; then
  [ -f "$replay_log" ] || die_usage "replay-run needs --replay-log FILE (an earlier run's events.lcmlog)"
  replay_log="$(cd "$(dirname "$replay_log")" && pwd)/$(basename "$replay_log")"
fi
[[ "$timeout_s" =~ ^[0-9]+$ ]] || die_usage "--timeout: expected whole seconds, got '$timeout_s'"
if [ -z "$scenario" ]; then
  if [ "$fault" = past-limit ]; then scenario="$root/tests/fault/past_limit.toml"
  else scenario="$root/scenarios/paper.toml"; fi
fi
[ -f "$scenario" ] || die_usage "--scenario: no such file '$scenario'"
scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"

logger_bin="$build/tools/logger/lvi_logger"
plant_bin="$build/plant/lvi_plant"
controller_bin="$build/controller/main/lvi_controller"
fault_bin="$build/tools/fault/lvi_fault"
keygen_bin="$build/tools/keygen/lvi_keygen"
for b in "$logger_bin" "$plant_bin" "$controller_bin" "$fault_bin" "$keygen_bin"; do
  [ -x "$b" ] || die_usage "missing binary '$b' (build first, or pass --build DIR)"
done
lvi_netns_require_root || exit 2
mkdir -p "$out" || die_usage "cannot create '$out'"
rm -f "$out"/*.out "$out"/*.err "$out"/summary.json "$out"/events.lcmlog "$out"/analyze.json "$out"/fault.json
if [ -n "$given_key" ]; then
  key=(--key-file "$given_key")
else
  rm -f "$out/lvi.key"
  "$keygen_bin" "$out/lvi.key" 2>/dev/null || die_usage "cannot make a key in '$out/lvi.key'"
  key=(--key-file "$out/lvi.key")
fi

lvi_scenario_load "$build/tools/lvi_sim/lvi_sim" "$scenario" || exit 2
q0="$(lvi_scenario_get q0)"
task_duration="$(lvi_scenario_get duration)"
url="udpm://239.255.76.67:7667?ttl=0"

ns="$(lvi_netns_unique_name)"
declare -A pid=()
cleanup() {
  trap - EXIT INT TERM
  for p in "${pid[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 0.2
  for p in "${pid[@]}"; do kill -KILL "$p" 2>/dev/null; done
  wait 2>/dev/null
  lvi_netns_delete "$ns"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
lvi_netns_create "$ns" || exit 1

# The processes under test run SCHED_FIFO (chrt) unless --no-rt: on a loaded build machine the
# plant and the controller otherwise lose 100 ms slices to compilers, which is a different
# fault (a stalled host) from the one under test.
rt=()
rt_low=()
if [ "$use_rt" -eq 1 ] && chrt -f 20 true 2>/dev/null; then rt=(chrt -f 20); rt_low=(chrt -f 10); fi
start() {  # start NAME CMD...
  local name="$1"; shift
  ip netns exec "$ns" "${rt[@]}" "$@" >"$out/$name.out" 2>"$out/$name.err" &
  pid[$name]=$!
}
alive() { [ -n "${pid[$1]:-}" ] && kill -0 "${pid[$1]}" 2>/dev/null; }
# Exit statuses are collected with `wait` in this shell (never in a $(...) subshell, which cannot
# wait for our children) and kept in rc_of[NAME].
declare -A rc_of=()
reap() {  # reap NAME: waits for NAME (already exited or about to) and records its status
  local rc=0
  [ -n "${rc_of[$1]:-}" ] && return 0
  wait "${pid[$1]}" 2>/dev/null || rc=$?
  rc_of[$1]="$rc"
}
now_ns() { date +%s%N; }
stop() {  # stop NAME: SIGTERM, wait up to 5 s, then SIGKILL; status in rc_of[NAME]
  local name="$1" i=0
  if alive "$name"; then
    kill -TERM "${pid[$name]}" 2>/dev/null
    while alive "$name" && [ $i -lt 50 ]; do sleep 0.1; i=$((i + 1)); done
    alive "$name" && kill -KILL "${pid[$name]}" 2>/dev/null
  fi
  reap "$name"
}
wait_exit() {  # wait_exit NAME SECONDS: waits for NAME to exit; rc_of[NAME] = status or "timeout"
  local name="$1" limit=$(( $2 * 10 )) i=0
  while alive "$name" && [ $i -lt "$limit" ]; do sleep 0.1; i=$((i + 1)); done
  if alive "$name"; then rc_of[$name]=timeout; else reap "$name"; fi
}
ns_run() { ip netns exec "$ns" "${rt[@]}" "$@"; }

facts=()  # "key": value JSON fragments for fault.json
fact() { facts+=("\"$1\": $2"); }
fact scenario "\"$scenario\""

logger_args=(--lcm-url "$url" --out "$out" --scenario "$(basename "$scenario" .toml)" --mode realtime
             --idle-timeout 2.0 --progress 0 --urdf "$root/models/puma560/puma560.urdf" "${key[@]}")
[ -n "$task_duration" ] && logger_args+=(--task-duration "$task_duration")
plant_args=(--mode realtime --lcm-url "$url" "${key[@]}")
[ -n "$q0" ] && plant_args+=(--q0 "$q0")
# bad-commands tests the command checks, not the watchdog: lvi_fault feeds the plant every 20 ms,
# and on a loaded 2-core machine one late feed tripped the 20 ms watchdog (mode safe at the end,
# a flake). 200 ms keeps the watchdog out of it; the watchdog has its own tests.
if [ "$fault" = bad-commands ]; then plant_args+=(--watchdog-timeout 0.2); fi
controller_args=(--scenario "$scenario" --mode realtime --lcm-url "$url" --quiet "${key[@]}")

start logger "$logger_bin" "${logger_args[@]}"
for _ in $(seq 50); do grep -q listening "$out/logger.out" "$out/logger.err" 2>/dev/null && break; sleep 0.1; done
alive logger || { echo "fault_run.sh: lvi_logger failed to start" >&2; cat "$out/logger.err" >&2; exit 1; }

relay_args=()
case "$fault" in
  drop)
    plant_args+=(--state-channel LVI_STATE_RAW)
    controller_args+=(--command-channel LVI_COMMAND_RAW)
    start relay "$fault_bin" relay --lcm-url "$url" "${key[@]}" --pair LVI_STATE_RAW:LVI_STATE \
      --pair LVI_COMMAND_RAW:LVI_COMMAND --drop "$drop" --seed "$seed"
    sleep 0.3 ;;
  past-limit)
    # The measured state starts past joint 3's lower limit (-3.927 rad); the plant's hard stops
    # are off so that it can start there.
    plant_args=(--mode realtime --lcm-url "$url" "${key[@]}" --no-limits
                --q0 "$(echo "$q0" | awk -F, -v OFS=, '{$3 = -4.0; print}')") ;;
esac

start plant "$plant_bin" "${plant_args[@]}"
sleep 0.3
alive plant || { echo "fault_run.sh: lvi_plant failed to start" >&2; cat "$out/plant.err" >&2; exit 1; }

t_start="$(now_ns)"
if [ "$fault" = bad-commands ]; then
  # The plant runs alone; lvi_fault is its controller and slips bad commands in.
  start injector "$fault_bin" bad-commands --lcm-url "$url" "${key[@]}" --repeat 5
  wait_exit injector "$timeout_s"; fact injector_status "\"${rc_of[injector]}\""
  fact plant_alive_after "$(alive plant && echo true || echo false)"
  stop plant; fact plant_status "\"${rc_of[plant]}\""
else
  if [ "$fault" = replay-run ]; then
    # The earlier run's states, as recorded (its MACs are valid under the reused key), from
    # before the controller's start on: a fresh controller must accept none of them.
    start replayer "$fault_bin" replay --lcm-url "$url" --log "$replay_log" --pace --unique --duration "$timeout_s"
    sleep 0.2
  fi
  start controller "$controller_bin" "${controller_args[@]}"
  case "$fault" in
    kill-controller|replay-resume)
      fact kill_at_s "$kill_at"
      sleep "$kill_at"
      t_kill="$(now_ns)"
      kill -KILL "${pid[controller]}"
      reap controller; fact controller_status "\"${rc_of[controller]}\""
      if [ "$fault" = replay-resume ]; then
        # Genuine states of this very run, recorded by the logger (its event log on disk so
        # far), replayed byte for byte while the controller restarts and resumes.
        seq_min="${replay_seqs%%,*}"; seq_max="${replay_seqs##*,}"
        start replayer "$fault_bin" replay --lcm-url "$url" --log "$out/events.lcmlog" \
          --seq-min "$seq_min" --seq-max "$seq_max" --copies-per-ms "$replay_rate" --duration "$timeout_s"
      fi
      sleep "$restart_after"
      # The same command line plus --resume: the controller waits for the measured state and
      # finishes the scenario's line from there (controller/control/resume.h).
      t_restart="$(now_ns)"
      fact restart_after_kill_s "$(awk -v a="$t_kill" -v b="$t_restart" 'BEGIN{printf "%.3f", (b-a)/1e9}')"
      start controller2 "$controller_bin" "${controller_args[@]}" --resume
      wait_exit controller2 "$timeout_s"; fact controller2_status "\"${rc_of[controller2]}\""
      # Its plan, from the "resume" object of its summary (last JSON line on stdout): the
      # measured q it resumed from, start fk(q), the original end point, the new duration.
      resume_json="$(python3 -c '
import json, sys
obj = None
for line in open(sys.argv[1]):
    line = line.strip()
    if line.startswith("{"):
        try: obj = json.loads(line)
        except ValueError: pass
print(json.dumps(obj.get("resume")) if obj else "null")' "$out/controller2.out" 2>/dev/null)"
      [ -n "$resume_json" ] || resume_json=null
      fact resume "$resume_json"
      fact restart_q "\"$(python3 -c 'import json, sys; r = json.loads(sys.argv[1]); print(",".join("%.17g" % x for x in r["q"]) if r else "")' "$resume_json" 2>/dev/null)\""
      if [ -n "${pid[replayer]:-}" ]; then
        stop replayer; fact replayer_status "\"${rc_of[replayer]}\""
        if [ -s "$out/replayer.out" ]; then fact replayer "$(tail -n 1 "$out/replayer.out")"; else fact replayer null; fi
      fi ;;
    replay-run)
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\""
      stop replayer; fact replayer_status "\"${rc_of[replayer]}\""
      if [ -s "$out/replayer.out" ]; then fact replayer "$(tail -n 1 "$out/replayer.out")"; else fact replayer null; fi ;;
    kill-plant)
      sleep "$kill_at"
      t_kill="$(now_ns)"
      kill -KILL "${pid[plant]}"
      reap plant; fact plant_status "\"${rc_of[plant]}\""
      wait_exit controller 10
      t_exit="$(now_ns)"
      fact controller_status "\"${rc_of[controller]}\""
      fact controller_exit_after_kill_s "$(awk -v a="$t_kill" -v b="$t_exit" 'BEGIN{printf "%.3f", (b-a)/1e9}')" ;;
    impostor)
      sleep 3
      ns_run "$fault_bin" impostor --lcm-url "$url" --tau 80 --rate 1000 --duration 2 >"$out/impostor.out" 2>"$out/impostor.err"
      if [ -s "$out/impostor.out" ]; then fact impostor "$(cat "$out/impostor.out")"; else fact impostor null; fi
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\"" ;;
    bad-states)
      sleep 1
      ns_run "$fault_bin" bad-states --lcm-url "$url" "${key[@]}" --repeat 5 >"$out/injector.out" 2>"$out/injector.err"
      if [ -s "$out/injector.out" ]; then fact injector "$(cat "$out/injector.out")"; else fact injector null; fi
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\"" ;;
    hostile)
      sleep "$hostile_start"
      ns_run "$fault_bin" hostile --lcm-url "$url" --capture 0.5 --duration "$hostile_duration" \
        --rate "$hostile_rate" --seed "$seed" "${hostile_flood[@]}" >"$out/hostile.out" 2>"$out/hostile.err"
      if [ -s "$out/hostile.out" ]; then fact hostile "$(cat "$out/hostile.out")"; else fact hostile null; fi
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\"" ;;
    wire-attack)
      [ ${#wire_specs[@]} -gt 0 ] || die_usage "wire-attack needs at least one --wire-attack SPEC"
      rss() { awk '/^VmRSS:/ {print $2}' "/proc/${pid[$1]}/status" 2>/dev/null || echo 0; }
      sleep "$hostile_start"
      rss_before="{\"plant\": $(rss plant), \"controller\": $(rss controller), \"logger\": $(rss logger)}"
      attackers=()
      i=0
      for spec in "${wire_specs[@]}"; do
        IFS=: read -r kinds chan rate <<<"$spec"
        # SCHED_FIFO 10, below the processes under test (20): the attacker reaches its rate on a
        # loaded machine (as one with a CPU of its own on the LAN would) but never preempts them.
        ip netns exec "$ns" "${rt_low[@]}" "$fault_bin" wire-attack --lcm-url "$url" --attack "$kinds" --channel "$chan" --rate "$rate" \
          --duration "$hostile_duration" --seed "$((seed + i))" >"$out/attack$i.out" 2>"$out/attack$i.err" &
        attackers+=($!); i=$((i + 1))
      done
      for a in "${attackers[@]}"; do wait "$a"; done
      rss_after="{\"plant\": $(rss plant), \"controller\": $(rss controller), \"logger\": $(rss logger)}"
      fact rss_kb "{\"before\": $rss_before, \"after\": $rss_after}"
      fact attacks "[$(for ((j = 0; j < i; j++)); do [ "$j" -gt 0 ] && printf ', '; if [ -s "$out/attack$j.out" ]; then cat "$out/attack$j.out"; else printf null; fi; done)]"
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\"" ;;
    keyless-controller)
      sleep 2
      # The same command line, but --insecure instead of the key: a second controller started
      # by mistake. Its commands carry no MAC; the plant must drop every one.
      keyless_args=()
      for a in "${controller_args[@]}"; do
        case "$a" in --key-file|"$out/lvi.key") ;; *) keyless_args+=("$a") ;; esac
      done
      start keyless "$controller_bin" "${keyless_args[@]}" --insecure --startup-timeout 2
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\""
      stop keyless; fact keyless_status "\"${rc_of[keyless]}\"" ;;
    none|drop|past-limit)
      wait_exit controller "$timeout_s"; fact controller_status "\"${rc_of[controller]}\"" ;;
  esac
  if [ -z "${rc_of[plant]:-}" ]; then stop plant; fact plant_status "\"${rc_of[plant]}\""; fi
fi
[ -n "${pid[relay]:-}" ] && stop relay >/dev/null
wait_exit logger 10
[ "${rc_of[logger]}" = timeout ] && { unset 'rc_of[logger]'; stop logger; }
fact logger_status "\"${rc_of[logger]}\""
t_end="$(now_ns)"
fact wall_s "$(awk -v a="$t_start" -v b="$t_end" 'BEGIN{printf "%.3f", (b-a)/1e9}')"

if [ -f "$out/events.lcmlog" ]; then
  "$fault_bin" analyze --log "$out/events.lcmlog" "${key[@]}" >"$out/analyze.json" 2>"$out/analyze.err"
fi
{ printf '{"fault": "%s"' "$fault"; for f in "${facts[@]}"; do printf ', %s' "$f"; done; printf '}\n'; } >"$out/fault.json"
echo "fault_run.sh: $fault done; outputs in $out"
exit 0
