#!/usr/bin/env bash
# Runs one experiment over LCM: starts lvi_logger, lvi_plant and lvi_controller for a scenario
# and scheme, waits for the controller to finish the task, stops everything cleanly (also on
# Ctrl-C), prints the summary and exits non-zero on failure.
#
# Usage: tools/launch.sh [options]
#   --scenario FILE     scenario TOML (default: scenarios/paper.toml)
#   --scheme NAME       redundancy-resolution scheme (default: the scenario's, else mtn)
#   --mode MODE         lockstep | realtime (default: realtime)
#   --rate HZ           control and plant step rate (default: the scenario's)
#   --no-rt             realtime mode: do not ask for SCHED_FIFO, mlockall, CPU pinning and the
#                       CPU-latency request (on by default where permitted: controller --fifo 80
#                       --mlockall on the last CPU, plant chrt -f 79 --mlockall on the one before,
#                       both holding the request; a one-line warning where not)
#   --no-cpu-latency-request  realtime mode: neither process holds the kernel's PM QoS CPU-latency
#                       request (by default both hold 0 us on /dev/cpu_dma_latency, as cyclictest
#                       does: idle CPUs poll instead of entering deep idle states; docs/RUNNING.md)
#   --plant-pageable    realtime mode: no --mlockall for lvi_plant (the rest as above; also
#                       implied for a build whose lvi_plant has no --mlockall)
#   --out DIR           output directory (default: BUILD/runs/<UTC time>-<scheme>-<mode>; from
#                       an install: ./runs/<UTC time>-<scheme>-<mode>)
#   --netns             run every process in a fresh network namespace (needs root), torn
#                       down afterwards even on Ctrl-C or failure: isolated, no cross-talk
#   --lcm-url URL       LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0,
#                       which keeps traffic on this host); add &split=1 for one port per direction
#                       (the commands on PORT+1; docs/RUNNING.md): --spy and --view then get the
#                       URL without it and see every channel but the commands
#   --key-file FILE     message-authentication key for all three processes (32 bytes, mode
#                       0600; default: a fresh key made for this run, DIR/lvi.key)
#   --insecure          run without a key: nothing signed or verified (every process warns)
#   --keep-key          keep the run's own key (DIR/lvi.key) after the run; by default it is
#                       deleted when the run ends (a recording is useless without it)
#   --spy               also start lcm-spy (tools/spy.sh) on the same URL (needs a display)
#   --view              also start the live view (tools/view.sh, docs/VIEWER.md) on the same URL
#                       and key, inside the namespace with --netns, and print its URL
#   --view-port PORT    the live view's HTTP port (default: 8080)
#   --view-wait S       start the run only when a page has opened the view, or after S seconds
#                       (default: 0, start at once)
#   --build DIR         build directory with the binaries (default: $LVI_BUILD_DIR, else the
#                       build/ beside tools/; where there is none, as installed by cmake --install,
#                       the binaries in PREFIX/bin beside PREFIX/share/lvictl/tools/launch.sh)
#   --timeout S         give up after S seconds of wall time (default: 600)
#   --plant-arg ARG     extra argument for lvi_plant (repeatable)
#   --controller-arg ARG  extra argument for lvi_controller (repeatable)
#   --logger-arg ARG    extra argument for lvi_logger (repeatable)
#   --logger-cpu N      pin lvi_logger to CPU N (taskset -c N; default: not pinned, the kernel's
#                       choice). In real time, the plant's CPU (the one before the last) keeps the
#                       logger off the controller's (docs/RUNNING.md, "Polling instead of sleeping")
#   --quiet             no progress lines (the summary is still printed)
#   --dry-run           print the commands and exit
#   -h, --help          this text
#
# Outputs in DIR (made with mode 0700; every file 0600: the script runs with umask 077):
# lvi.key (only with --keep-key; unless --key-file or --insecure), events.lcmlog
# (lcm-logplayer), ticks.csv, summary.json, and each process's
# output in logger.log, plant.log, controller.log (view.log with --view). Exit status: 0 when every process ended
# cleanly and the summary says completed and not diverged; 1 on failure; 2 on bad usage;
# 130 when interrupted. See docs/RUNNING.md.
set -uo pipefail
# Everything this script makes (the run directory, the key, the event log, the logs) is private.
umask 077

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
# shellcheck source=tools/netns.sh
source "$here/netns.sh"
# shellcheck source=tools/scenario_settings.sh
source "$here/scenario_settings.sh"

usage() { sed -n '2,58p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die_usage() { echo "launch.sh: $*" >&2; exit 2; }
say() { echo "launch.sh: $*"; }

scenario="$root/scenarios/paper.toml"
scheme=""
mode="realtime"
plant_lock=1
rate=""
out=""
use_netns=0
lcm_url=""
spy=0
view=0
view_port=8080
view_wait=0
build="${LVI_BUILD_DIR:-}"
timeout_s=600
key_file=""
keep_key=0
insecure=0
quiet=0
dry_run=0
rt=1
cpu_latency=1
plant_args=()
controller_args=()
logger_args=()
logger_cpu=""

need_value() { [ $# -ge 2 ] && [ -n "$2" ] || die_usage "$1 needs a value (see --help)"; }
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --scenario) need_value "$@"; scenario="$2"; shift 2 ;;
    --scheme) need_value "$@"; scheme="$2"; shift 2 ;;
    --mode) need_value "$@"; mode="$2"; shift 2 ;;
    --rate) need_value "$@"; rate="$2"; shift 2 ;;
    --out) need_value "$@"; out="$2"; shift 2 ;;
    --netns) use_netns=1; shift ;;
    --lcm-url) need_value "$@"; lcm_url="$2"; shift 2 ;;
    --key-file) need_value "$@"; key_file="$2"; shift 2 ;;
    --keep-key) keep_key=1; shift ;;
    --insecure) insecure=1; shift ;;
    --spy) spy=1; shift ;;
    --view) view=1; shift ;;
    --view-port) need_value "$@"; view_port="$2"; shift 2 ;;
    --view-wait) need_value "$@"; view_wait="$2"; shift 2 ;;
    --build) need_value "$@"; build="$2"; shift 2 ;;
    --timeout) need_value "$@"; timeout_s="$2"; shift 2 ;;
    --plant-arg) need_value "$@"; plant_args+=("$2"); shift 2 ;;
    --controller-arg) need_value "$@"; controller_args+=("$2"); shift 2 ;;
    --logger-arg) need_value "$@"; logger_args+=("$2"); shift 2 ;;
    --logger-cpu) need_value "$@"; logger_cpu="$2"; shift 2 ;;
    --plant-pageable) plant_lock=0; shift ;;
    --quiet) quiet=1; shift ;;
    --no-rt) rt=0; shift ;;
    --no-cpu-latency-request) cpu_latency=0; shift ;;
    --dry-run) dry_run=1; shift ;;
    *) die_usage "unknown option '$1' (see --help)" ;;
  esac
done

case "$mode" in lockstep|realtime) ;; *) die_usage "--mode: expected lockstep or realtime, got '$mode'" ;; esac
if [ -n "$rate" ] && ! [[ "$rate" =~ ^[0-9]+([.][0-9]+)?$ && ! "$rate" =~ ^0+([.]0+)?$ ]]; then
  die_usage "--rate: expected a positive number of Hz, got '$rate'"
fi
[[ "$timeout_s" =~ ^[0-9]+$ ]] && [ "$timeout_s" -gt 0 ] ||
  die_usage "--timeout: expected a positive whole number of seconds, got '$timeout_s'"
[ -z "$scheme" ] || [[ "$scheme" =~ ^[A-Za-z0-9_]+$ ]] || die_usage "--scheme: expected a name like mtn, got '$scheme'"
if [ -n "$logger_cpu" ]; then
  [[ "$logger_cpu" =~ ^[0-9]+$ ]] && [ "$logger_cpu" -lt "$(nproc 2>/dev/null || echo 1)" ] ||
    die_usage "--logger-cpu: expected a CPU number below $(nproc 2>/dev/null || echo 1), got '$logger_cpu'"
  command -v taskset >/dev/null || die_usage "--logger-cpu: taskset not found (util-linux)"
fi
[[ "$view_wait" =~ ^[0-9]+$ ]] || die_usage "--view-wait: expected a whole number of seconds, got '$view_wait'"
[[ "$view_port" =~ ^[0-9]+$ ]] && [ "$view_port" -le 65535 ] || die_usage "--view-port: expected a port number, got '$view_port'"
[ -f "$scenario" ] || die_usage "--scenario: no such file '$scenario'"
scenario="$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")"

if [ -z "$lcm_url" ]; then lcm_url="${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}"; fi
export LCM_DEFAULT_URL="$lcm_url"

[ "$insecure" -eq 1 ] && [ -n "$key_file" ] && die_usage "--key-file and --insecure exclude each other"
if [ -n "$key_file" ]; then
  [ -f "$key_file" ] || die_usage "--key-file: no such file '$key_file'"
  key_file="$(cd "$(dirname "$key_file")" && pwd)/$(basename "$key_file")"
fi

# The binaries: a build tree (--build, $LVI_BUILD_DIR, else build/ beside tools/ when it has the
# controller), else an install (<prefix>/share/lvictl/tools/launch.sh, binaries in <prefix>/bin).
installed_bin="$(cd "$here/../../.." 2>/dev/null && pwd)/bin"
if [ -z "$build" ] && [ ! -x "$root/build/controller/main/lvi_controller" ] &&
   [ -x "$installed_bin/lvi_controller" ]; then
  build=""
  logger_bin="$installed_bin/lvi_logger"
  plant_bin="$installed_bin/lvi_plant"
  controller_bin="$installed_bin/lvi_controller"
  keygen_bin="$installed_bin/lvi_keygen"
  sim_bin="$installed_bin/lvi_sim"
  runs_dir="$PWD/runs"
else
  build="${build:-$root/build}"
  logger_bin="$build/tools/logger/lvi_logger"
  plant_bin="$build/plant/lvi_plant"
  controller_bin="$build/controller/main/lvi_controller"
  keygen_bin="$build/tools/keygen/lvi_keygen"
  sim_bin="$build/tools/lvi_sim/lvi_sim"
  runs_dir="$build/runs"
fi
if [ "$dry_run" -eq 0 ]; then
  bins=("$logger_bin" "$plant_bin" "$controller_bin")
  [ "$insecure" -eq 0 ] && [ -z "$key_file" ] && bins+=("$keygen_bin")
  for b in "${bins[@]}"; do
    [ -x "$b" ] || die_usage "missing binary '$b' (build first: cmake --build ${build:-build}, or pass --build DIR)"
  done
fi

# The scenario's settings come from the binaries' own parser (tools/scenario_settings.sh:
# lvi_sim --print-scenario), never from a reader of this script's.
lvi_scenario_load "$sim_bin" "$scenario" || exit 2
scenario_get() { lvi_scenario_get "$1"; }
# The task length the controller must reach for the run to count as completed.
task_duration="$(scenario_get duration)"
# The plant starts where the scenario starts, with the same robot description.
q0="$(scenario_get q0)"
urdf="$(scenario_get urdf)"
[ -z "$urdf" ] || [ -f "$urdf" ] || die_usage "the scenario's urdf '$urdf' does not exist"
if [ -z "$scheme" ]; then scheme="$(scenario_get scheme)"; fi
scenario_rate="$(scenario_get rate_hz)"

if [ -z "$out" ]; then out="$runs_dir/$(date -u +%Y%m%dT%H%M%SZ)-$scheme-$mode"; fi

scenario_label="$(basename "$scenario" .toml)"
# Authentication: the same key (or --insecure) for all three processes.
if [ "$insecure" -eq 1 ]; then
  auth_args=(--insecure)
else
  auth_args=(--key-file "${key_file:-$out/lvi.key}")
fi
# The logger records every message; in lockstep the loop runs as fast as the three processes
# allow (~30 us a tick), so a 4 MB socket receive buffer (LCM's recv_buf_size; the kernel caps it
# at net.core.rmem_max) gives it ~4000 ticks of slack for a stall instead of ~200 with the default.
logger_url="$lcm_url"
if [[ "$lcm_url" == udpm://* && "$lcm_url" != *recv_buf_size* ]]; then
  if [[ "$lcm_url" == *\?* ]]; then logger_url="$lcm_url&recv_buf_size=4194304"; else logger_url="$lcm_url?recv_buf_size=4194304"; fi
fi
# The LCM library's processes (--spy, --view) open one port: the URL without our split option
# (they would warn about it), so they see PORT, i.e. every channel but the commands.
lib_url="$(printf '%s' "$lcm_url" | sed -E 's/([?&])split=[01](&|$)/\1/; s/[?&]$//')"
logger_cmd=("$logger_bin" --lcm-url "$logger_url" --out "$out" --scenario "$scenario_label" --scheme "$scheme"
            --mode "$mode" --idle-timeout 1.0 "${auth_args[@]}")
if [ -n "$rate" ]; then logger_cmd+=(--rate "$rate"); elif [ -n "$scenario_rate" ]; then logger_cmd+=(--rate "$scenario_rate"); fi
[ -n "$task_duration" ] && logger_cmd+=(--task-duration "$task_duration")
[ -n "$urdf" ] && logger_cmd+=(--urdf "$urdf")
[ "$quiet" -eq 1 ] && logger_cmd+=(--progress 0)
logger_cmd+=("${logger_args[@]}")
[ -n "$logger_cpu" ] && logger_cmd=(taskset -c "$logger_cpu" "${logger_cmd[@]}")
plant_cmd=("$plant_bin" --mode "$mode" --lcm-url "$lcm_url" "${auth_args[@]}")
[ -n "$q0" ] && plant_cmd+=(--q0 "$q0")
[ -n "$urdf" ] && plant_cmd+=(--urdf "$urdf")
plant_cmd+=("${plant_args[@]}")
controller_cmd=("$controller_bin" --scenario "$scenario" --scheme "$scheme" --mode "$mode" --lcm-url "$lcm_url"
                "${auth_args[@]}")
[ -n "$rate" ] && controller_cmd+=(--rate "$rate")
[ -n "$rate" ] && plant_cmd+=(--rate "$rate")
# has_option BIN FLAG: BIN's --help names FLAG (an older build's may not). The help is read whole
# first: `--help | grep -q` fails under pipefail when grep exits before BIN has written it all.
has_option() { local h; h="$("$1" --help 2>/dev/null)" || true; [[ "$h" == *"$2"* ]]; }
# Real time: the controller's own SCHED_FIFO, mlockall and pinning; the plant through chrt and
# taskset. Each only where this host permits it (root or an rtprio limit; two CPUs or more).
if [ "$mode" = realtime ] && [ "$rt" -eq 1 ]; then
  ncpu="$(nproc 2>/dev/null || echo 1)"
  if chrt -f 1 true 2>/dev/null; then
    controller_cmd+=(--fifo 80 --mlockall)
    # An older build's lvi_plant has no --mlockall: run it pageable, as it always ran.
    if [ "$plant_lock" -eq 1 ] && has_option "$plant_bin" --mlockall; then
      plant_cmd+=(--mlockall)
    fi
    plant_cmd=(chrt -f 79 "${plant_cmd[@]}")
  else
    echo "launch.sh: warning: SCHED_FIFO not permitted here (needs root or an rtprio limit); real time on the default scheduler" >&2
  fi
  if [ "$ncpu" -ge 2 ] && command -v taskset >/dev/null; then
    controller_cmd+=(--cpu "$((ncpu - 1))")
    plant_cmd=(taskset -c "$((ncpu - 2))" "${plant_cmd[@]}")
  else
    echo "launch.sh: warning: fewer than 2 CPUs (or no taskset): controller and plant not pinned" >&2
  fi
fi
# Real time: the kernel's CPU-latency request (0 us), held by the controller by default and by
# the plant with --cpu-latency-us; only as root (the device is mode 0600), else off with one line.
# A build without the options: as it always ran.
if [ "$mode" = realtime ]; then
  if [ "$rt" -eq 1 ] && [ "$cpu_latency" -eq 1 ] && [ ! -w /dev/cpu_dma_latency ]; then
    echo "launch.sh: warning: /dev/cpu_dma_latency not writable (needs root): no CPU-latency request" >&2
    cpu_latency=0
  fi
  if [ "$rt" -eq 1 ] && [ "$cpu_latency" -eq 1 ]; then
    if has_option "$plant_bin" --cpu-latency-us; then
      plant_cmd+=(--cpu-latency-us 0)
    fi
  elif has_option "$controller_bin" --no-cpu-latency-request; then
    controller_cmd+=(--no-cpu-latency-request)
  fi
fi
controller_cmd+=("${controller_args[@]}")

if [ "$dry_run" -eq 1 ]; then
  [ "$use_netns" -eq 1 ] && echo "netns: <unique name> (ip netns add; lo up; multicast on; 224.0.0.0/4 dev lo)"
  printf 'logger:'; printf ' %q' "${logger_cmd[@]}"; echo
  printf 'plant:'; printf ' %q' "${plant_cmd[@]}"; echo
  printf 'controller:'; printf ' %q' "${controller_cmd[@]}"; echo
  exit 0
fi

if [ "$use_netns" -eq 1 ]; then
  lvi_netns_require_root || exit 2
fi
mkdir -p "$out" || die_usage "cannot create --out directory '$out'"
own_key=""
if [ "$insecure" -eq 0 ] && [ -z "$key_file" ]; then
  # A fresh key per run (the default is secure): made before any process starts, deleted when
  # the run ends unless --keep-key.
  rm -f "$out/lvi.key"
  "$keygen_bin" "$out/lvi.key" 2>/dev/null || die_usage "cannot make a key in '$out/lvi.key' ($keygen_bin failed)"
  own_key="$out/lvi.key"
fi

ns=""
prefix=()
declare -A pid=()
interrupted=0

stop_proc() {  # stop_proc NAME [grace seconds]: TERM, then KILL after the grace period
  local name="$1" grace="${2:-5}" p="${pid[$1]:-}"
  [ -n "$p" ] || return 0
  if kill -0 "$p" 2>/dev/null; then
    kill -TERM "$p" 2>/dev/null
    local i=0
    while kill -0 "$p" 2>/dev/null && [ "$i" -lt $((grace * 10)) ]; do sleep 0.1; i=$((i + 1)); done
    if kill -0 "$p" 2>/dev/null; then
      echo "launch.sh: $name did not stop within ${grace} s; killing it" >&2
      kill -KILL "$p" 2>/dev/null
    fi
  fi
}

cleanup() {
  # Once: no EXIT trap again, and INT/TERM ignored rather than reset, so that a Ctrl-C (or a
  # test's SIGINT) arriving during the teardown neither kills the script halfway (processes left
  # running, the network namespace left behind) nor starts it again. The teardown is bounded by
  # stop_proc's grace periods.
  trap - EXIT
  trap '' INT TERM
  stop_proc spy 2
  stop_proc view 3
  stop_proc controller 3
  stop_proc plant 3
  stop_proc logger 5
  wait 2>/dev/null
  if [ -n "$ns" ]; then lvi_netns_delete "$ns"; fi
  if [ -n "$own_key" ] && [ "$keep_key" -eq 0 ]; then rm -f "$own_key"; fi
}
on_interrupt() {
  interrupted=1
  echo >&2
  echo "launch.sh: interrupted; stopping (the logger writes its summary)" >&2
  stop_proc controller 3
  stop_proc plant 3
  stop_proc logger 5
  wait "${pid[logger]:-}" 2>/dev/null
  [ -f "$out/summary.json" ] && echo "launch.sh: partial summary in $out/summary.json" >&2
  cleanup
  exit 130
}
trap cleanup EXIT
trap on_interrupt INT TERM

if [ "$use_netns" -eq 1 ]; then
  ns="$(lvi_netns_unique_name)"
  lvi_netns_create "$ns" || { ns=""; exit 1; }
  prefix=(ip netns exec "$ns")
  say "network namespace $ns"
fi

start() {  # start NAME CMD...: output to $out/NAME.log (and the terminal for the logger)
  local name="$1"
  shift
  if [ "$name" = logger ] && [ "$quiet" -eq 0 ]; then
    "${prefix[@]}" "$@" > >(tee -i "$out/$name.log") 2>&1 &
  else
    "${prefix[@]}" "$@" >"$out/$name.log" 2>&1 &
  fi
  pid[$name]=$!
}

alive() { kill -0 "${pid[$1]}" 2>/dev/null; }
status_of() { local rc=0; wait "${pid[$1]}" 2>/dev/null || rc=$?; echo "$rc"; }

say "scenario $scenario_label, scheme $scheme, mode $mode${rate:+, rate $rate Hz}, LCM $lcm_url"
if [ "$insecure" -eq 1 ]; then
  echo "launch.sh: WARNING: --insecure: messages are neither signed nor verified" >&2
else
  say "key ${key_file:-$out/lvi.key}"
fi
say "outputs in $out"

if [ "$view" -eq 1 ]; then
  # The live view first, so it sees the run from its first state; it is ready when it prints its URL.
  view_cmd=("$here/view.sh" --lcm-url "$lib_url" "${auth_args[@]}" --scenario "$scenario" --port "$view_port")
  [ -n "$build" ] && view_cmd+=(--build "$build")
  start view "${view_cmd[@]}"
  view_url=""
  for _ in $(seq 600); do
    view_url="$(sed -n 's/^view: \(http.*\)$/\1/p' "$out/view.log" 2>/dev/null | head -n 1)"
    [ -n "$view_url" ] && break
    alive view || break
    sleep 0.1
  done
  if [ -z "$view_url" ]; then
    echo "launch.sh: the live view failed to start:" >&2
    tail -n 3 "$out/view.log" >&2
    exit 1
  fi
  if [ -n "$ns" ]; then
    say "view: $view_url (inside namespace $ns: ip netns exec $ns <browser> $view_url)"
  else
    say "view: $view_url"
  fi
  if [ "$view_wait" -gt 0 ]; then
    say "waiting up to $view_wait s for a page to open the view"
    for _ in $(seq $((view_wait * 10))); do
      grep -q "^view: a page connected" "$out/view.log" 2>/dev/null && break
      sleep 0.1
    done
  fi
fi

start logger "${logger_cmd[@]}"
for _ in $(seq 50); do
  grep -q "listening" "$out/logger.log" 2>/dev/null && break
  alive logger || break
  sleep 0.1
done
if ! alive logger; then
  rc="$(status_of logger)"
  echo "launch.sh: lvi_logger failed to start (exit $rc):" >&2
  tail -n 5 "$out/logger.log" >&2
  exit 1
fi

if [ "$spy" -eq 1 ]; then
  if [ -z "${DISPLAY:-}" ]; then
    echo "launch.sh: --spy needs a display (DISPLAY is not set); continuing without lcm-spy" >&2
  else
    start spy "$here/spy.sh" --lcm-url "$lib_url" ${build:+--build "$build"}
  fi
fi

start plant "${plant_cmd[@]}"
start controller "${controller_cmd[@]}"

failure=""
start_time=$SECONDS
spy_warned=0
while alive controller; do
  if [ -n "${pid[spy]:-}" ] && [ "$spy_warned" -eq 0 ] && ! alive spy; then
    echo "launch.sh: lcm-spy exited (see $out/spy.log); the run goes on" >&2
    spy_warned=1
  fi
  if ! alive plant; then failure="lvi_plant exited early (exit $(status_of plant)); see $out/plant.log"; break; fi
  if ! alive logger; then failure="lvi_logger exited early (exit $(status_of logger)); see $out/logger.log"; break; fi
  if [ $((SECONDS - start_time)) -ge "$timeout_s" ]; then failure="timed out after $timeout_s s"; break; fi
  sleep 0.2
done

controller_rc=""
if [ -z "$failure" ]; then
  controller_rc="$(status_of controller)"
  [ "$controller_rc" -eq 0 ] || failure="lvi_controller exited with status $controller_rc; see $out/controller.log"
fi

# The task is over (or failed): stop the plant, let the logger see the silence and finish.
plant_rc=""
if alive plant; then
  stop_proc plant 5
  plant_rc="$(status_of plant)"
  case "$plant_rc" in 0|143) ;; *) [ -n "$failure" ] || failure="lvi_plant exited with status $plant_rc on SIGTERM; see $out/plant.log" ;; esac
fi
stop_proc controller 3
for _ in $(seq 50); do alive logger || break; sleep 0.1; done
stop_proc logger 5
logger_rc="$(status_of logger)"
[ "$logger_rc" -eq 0 ] || [ -n "$failure" ] || failure="lvi_logger exited with status $logger_rc; see $out/logger.log"

if [ "$quiet" -eq 1 ] && [ -f "$out/logger.log" ]; then
  sed -n '/^lvi_logger summary:/,$p' "$out/logger.log"
fi

summary="$out/summary.json"
if [ ! -f "$summary" ]; then
  [ -n "$failure" ] || failure="no summary written ($summary)"
else
  grep -q '"diverged": false' "$summary" || [ -n "$failure" ] || failure="the run diverged (see $summary)"
  grep -q '"completed": true' "$summary" || [ -n "$failure" ] || failure="the run did not complete (see $summary)"
fi

if [ -n "$failure" ]; then
  echo "launch.sh: FAILED: $failure" >&2
  for f in controller plant; do
    if [ -s "$out/$f.log" ]; then echo "--- last lines of $out/$f.log" >&2; tail -n 5 "$out/$f.log" >&2; fi
  done
  exit 1
fi
say "OK: summary $summary"
exit 0
