#!/usr/bin/env bash
# Real-time measurements of issue 22 (docs/results/paths_targets.md), for a quiet machine. Needs
# root (a network namespace of its own per run, tools/netns.sh; nothing leaves it).
#
#   tools/results/targets_realtime.sh [--scheme S] [--build DIR] [--out DIR] [--no-rt]
#       Streamed targets: tools/launch.sh --mode realtime (with SCHED_FIFO, mlockall and CPU
#       pinning unless --no-rt) on scenarios/panda_targets.toml (duration 34 s), then
#       lvi_target --from-file scenarios/panda_targets.csv (each after the last was reached), then
#       a target and 0.5 s later another one in mid-move (--wait). Prints one table row: scheme,
#       completed, max |e_p| (logger), violations p/v/a/tau (logger), misses / ticks (controller),
#       reached / sent, and each reached target's reach time against its bound (below).
#   tools/results/targets_realtime.sh --paths [--schemes "S ..."] [--build DIR] [--out DIR] [--no-rt]
#       Paths: scenarios/puma_waypoints.toml and scenarios/panda_circle.toml in real time for
#       every QP scheme (default: mtn iwt man mke mvn pinv_man pinv_mvn); one row per scheme:
#       max |e_p| and violations of each path, the circle's max angle (tools/lvi_model/pose_error.py,
#       from the URDF alone).
#   -h, --help   this text
#
# Reach-time bound of a target (computed here, from the distances and limits only): the later of
# the position's and the rotation's time-optimal rest-to-rest times (bang-bang / trapezoid:
# D / V + V / A when D >= V^2 / A, else 2 sqrt(D / A)) from the previous target (the start pose
# for the first), plus 0.5 s. The target sent in mid-move starts from a moving reference: its bound
# is V / A (stopping from full speed) plus the optimal time over the longest distance to it from
# the segment being followed, lengthened by the stopping distance V^2 / (2 A), plus 0.5 s. The
# first of the two is replaced in mid-move (it is not reached: sent 9, reached 8 is complete).
# Outputs: DIR (default: a fresh /tmp/lvi-targets-rt.XXXX) keeps each run's directory.
# Exit status: 0 the runs completed (the row says whether the goals are met); 1 a run failed;
# 2 bad usage.
set -uo pipefail
umask 077
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
# shellcheck source=tools/netns.sh
source "$root/tools/netns.sh"

usage() { sed -n '2,29p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die_usage() { echo "targets_realtime.sh: $*" >&2; exit 2; }

scheme="man"
schemes="mtn iwt man mke mvn pinv_man pinv_mvn"
build="$root/build"
out=""
paths=0
rt=()
while [ $# -gt 0 ]; do
  case "$1" in
    --scheme) [ $# -ge 2 ] || die_usage "--scheme needs a value"; scheme="$2"; shift 2 ;;
    --schemes) [ $# -ge 2 ] || die_usage "--schemes needs a value"; schemes="$2"; shift 2 ;;
    --build) [ $# -ge 2 ] || die_usage "--build needs a value"; build="$2"; shift 2 ;;
    --out) [ $# -ge 2 ] || die_usage "--out needs a value"; out="$2"; shift 2 ;;
    --paths) paths=1; shift ;;
    --no-rt) rt=(--no-rt); shift ;;
    -h|--help) usage; exit 0 ;;
    *) die_usage "unknown option '$1' (see --help)" ;;
  esac
done
[ -x "$build/tools/lvi_target/lvi_target" ] || die_usage "no $build/tools/lvi_target/lvi_target (--build DIR)"
[ -x "$build/tools/keygen/lvi_keygen" ] || die_usage "no $build/tools/keygen/lvi_keygen (--build DIR)"
lvi_netns_require_root || exit 2
[ -n "$out" ] || out="$(mktemp -d /tmp/lvi-targets-rt.XXXX)"
mkdir -p "$out" || die_usage "cannot make $out"
url="udpm://239.255.76.67:7667?ttl=0"

# One path run: launch.sh makes and removes its own namespace (--netns).
run_path() {  # scenario scheme dir
  "$root/tools/launch.sh" --build "$build" --scenario "$1" --scheme "$2" --mode realtime "${rt[@]}" \
    --netns --out "$3" --quiet >"$3.launch.out" 2>&1
}

if [ "$paths" -eq 1 ]; then
  fail=0
  for s in $schemes; do
    run_path "$root/scenarios/puma_waypoints.toml" "$s" "$out/waypoints-$s" || fail=1
    run_path "$root/scenarios/panda_circle.toml" "$s" "$out/circle-$s" || fail=1
  done
  python3 - "$out" "$root" $schemes <<'PY'
import json, os, subprocess, sys
out, root, schemes = sys.argv[1], sys.argv[2], sys.argv[3:]
def summ(d):
    try:
        return json.load(open(os.path.join(d, "summary.json")))
    except (OSError, ValueError):
        return None
def viol(j):
    lv = j["limit_violations"]
    return "/".join(str(lv[k]) for k in ("position", "velocity", "acceleration", "torque"))
print("| scheme | puma_waypoints completed | max \\|e_p\\| (m) | violations p/v/a/τ | panda_circle completed "
      "| max \\|e_p\\| (m) | max angle (rad) | violations p/v/a/τ |")
print("|---|---|---|---|---|---|---|---|")
for s in schemes:
    w, c = summ(f"{out}/waypoints-{s}"), summ(f"{out}/circle-{s}")
    angle = "—"
    csv = f"{out}/circle-{s}/ticks.csv"
    if os.path.exists(csv):
        r = subprocess.run([sys.executable, f"{root}/tools/lvi_model/pose_error.py", "--urdf",
                            f"{root}/models/panda/panda.urdf", "--frame", "panda_hand_tcp",
                            "--scenario", f"{root}/scenarios/panda_circle.toml", csv],
                           capture_output=True, text=True)
        if r.returncode == 0:
            angle = "%.3g" % json.loads(r.stdout.strip().splitlines()[-1])["max_orientation_error_rad"]
    cell = lambda j: ("yes" if j["completed"] and not j["diverged"] else "no",
                      "%.3g" % j["ee_error_max_m"], viol(j)) if j else ("failed", "—", "—")
    cw, cc = cell(w), cell(c)
    print(f"| {s} | {cw[0]} | {cw[1]} | {cw[2]} | {cc[0]} | {cc[1]} | {angle} | {cc[2]} |")
PY
  echo "runs in $out"
  exit "$fail"
fi

# Streamed targets, in one namespace of this script's own (launch.sh and lvi_target share it).
ns="$(lvi_netns_unique_name)"
lpid=""
cleanup() {
  [ -n "$lpid" ] && kill -TERM "$lpid" 2>/dev/null && wait "$lpid" 2>/dev/null
  lvi_netns_delete "$ns"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
lvi_netns_create "$ns" || exit 1
scn="$out/panda_targets.toml"
sed -e 's/^duration = .*/duration = 34.0/' \
    -e "s|^urdf = .*|urdf = \"$root/models/panda/panda.urdf\"|" "$root/scenarios/panda_targets.toml" >"$scn"
"$build/tools/keygen/lvi_keygen" "$out/lvi.key" >/dev/null || exit 1
ip netns exec "$ns" "$root/tools/launch.sh" --build "$build" --scenario "$scn" --scheme "$scheme" \
  --mode realtime "${rt[@]}" --lcm-url "$url" --key-file "$out/lvi.key" --out "$out/run" --quiet \
  >"$out/launch.out" 2>&1 &
lpid=$!
target=(ip netns exec "$ns" "$build/tools/lvi_target/lvi_target" --lcm-url "$url" --key-file "$out/lvi.key" --timeout 15)
fail=0
"${target[@]}" --from-file "$root/scenarios/panda_targets.csv" >"$out/from_file.out" 2>&1 ||
  { echo "targets_realtime.sh: lvi_target --from-file failed (see $out/from_file.out)" >&2; fail=1; }
# Mid-move: P1, then 0.5 s later P2 (the last target of the file left the TCP at the start pose).
p1="0.40689 0.05 0.48688"
p2="0.35689 -0.10 0.43688"
# shellcheck disable=SC2086
"${target[@]}" --position $p1 >"$out/mid1.out" 2>&1 || fail=1
sleep 0.5
# shellcheck disable=SC2086
"${target[@]}" --position $p2 --wait >"$out/mid2.out" 2>&1 || fail=1
lrc=0
wait "$lpid" || lrc=$?
lpid=""
[ "$lrc" -eq 0 ] || { echo "targets_realtime.sh: launch.sh exited $lrc (see $out/launch.out)" >&2; fail=1; }

python3 - "$out" "$root" "$scheme" "$p1" "$p2" <<'PY' || fail=1
import json, math, sys, tomllib
out, root, scheme = sys.argv[1:4]
p1, p2 = [list(map(float, a.split())) for a in sys.argv[4:6]]
scn = tomllib.load(open(f"{out}/panda_targets.toml", "rb"))
d = scn["targets"]
V0, A0 = d["max_speed"], d["max_acceleration"]
W, AW = d["max_angular_speed"], d["max_angular_acceleration"]

def opt(D, V, A):
    return D / V + V / A if D >= V * V / A else 2.0 * math.sqrt(D / A)

def rot(r):  # rotation vector -> matrix
    th = math.sqrt(sum(x * x for x in r))
    if th == 0.0:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    x, y, z = (c / th for c in r)
    c, s, v = math.cos(th), math.sin(th), 1.0 - math.cos(th)
    return [[c + x * x * v, x * y * v - z * s, x * z * v + y * s],
            [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
            [z * x * v - y * s, z * y * v + x * s, c + z * z * v]]

def angle(Ra, Rb):
    tr = sum(Ra[k][i] * Rb[k][i] for i in range(3) for k in range(3))
    return math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0)))

dist = lambda a, b: math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)))
# The file's targets: t_s, x, y, z[, V, A[, rx, ry, rz]].
rows = []
for line in open(f"{root}/scenarios/panda_targets.csv"):
    line = line.split("#")[0].strip()
    if not line or line[0].isalpha():
        continue
    v = [float(x) for x in line.split(",")]
    rows.append((v[1:4], v[4] if len(v) > 4 and v[4] > 0 else V0, v[5] if len(v) > 5 and v[5] > 0 else A0,
                 v[6:9] if len(v) == 9 else None))
start, R = [0.30689, 0.0, 0.48688], rot([math.pi, 0.0, 0.0])  # the TCP at q0 (panda_targets.csv)
bounds, prev = [], start
for p, V, A, r in rows:
    Rg = rot(r) if r else R
    bounds.append(max(opt(dist(prev, p), V, A), opt(angle(R, Rg), W, AW)) + 0.5)
    prev, R = p, Rg
# The mid-move target: stop from full speed, then from the farthest point of the segment prev -> p1.
far = max(dist(prev, p2), dist(p1, p2)) + V0 * V0 / (2 * A0)
bounds.append(V0 / A0 + opt(far, V0, A0) + 0.5)
sent = len(rows) + 2
ctl = json.loads(open(f"{out}/run/controller.log").read().strip().splitlines()[-1])
log = json.load(open(f"{out}/run/summary.json"))
t = ctl["targets"]
lv = log["limit_violations"]
viol = "/".join(str(lv[k]) for k in ("position", "velocity", "acceleration", "torque"))
# The seqs lvi_target sent (one JSON line per target): the file's, then the mid-move pair.
seqs = lambda f: [json.loads(l)["seq"] for l in open(f"{out}/{f}") if l.startswith("{")]
want = seqs("from_file.out")[: len(rows)]
want += [None] * (len(rows) - len(want)) + (seqs("mid2.out") or [None])
times = []
for k, seq in enumerate(want):
    if seq is not None and seq in t["reach_seq"]:
        s = t["reach_s"][t["reach_seq"].index(seq)]
        times.append("%.3f%s%.3f" % (s, " ≤ " if s <= bounds[k] else " > ", bounds[k]))
    else:
        times.append("not reached")
completed = log["completed"] and not log["diverged"] and ctl.get("exit") == "completed"
print("| scheme | completed | max \\|e_p\\| (m) | violations p/v/a/τ | misses / ticks | reached / sent | "
      "reach time ≤ bound (s), targets 1-7, then the mid-move one |")
print("|---|---|---|---|---|---|---|")
print(f"| {scheme} | {'yes' if completed else 'no'} | {log['ee_error_max_m']:.3g} | {viol} | "
      f"{ctl['deadline_misses']} / {ctl['ticks']} | {t['reached']} / {sent} | {', '.join(times)} |")
print(f"given up {t['given_up']}, rejected {json.dumps(t['rejected'])}, fifo {ctl.get('fifo')}, "
      f"plant missing events {ctl.get('plant_missing_events')}")
PY
echo "run in $out/run"
exit "$fail"
