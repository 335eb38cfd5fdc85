#!/usr/bin/env bash
# Gets Pinocchio (PyPI `pin`, which ships its C++ headers, libraries and CMake files) into a
# virtual environment OUTSIDE the repository, reconfigures the build so bench_model builds its
# Pinocchio comparison, and checks that Pinocchio's own URDF reader gives the same Panda as
# lvi_model (H, c + g, J_pose at a few states), so the bench compares the same model.
#
# Usage: bench/model/setup_pinocchio.sh [--venv DIR] [--build DIR]
#   --venv DIR   where the venv goes (default /tmp/lvi-pin-venv; never inside the repository)
#   --build DIR  the CMake build directory (default ./build, already configured)
# Then: build/bench/model/bench_model --benchmark_filter='Panda|Pinocchio' \
#         --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
venv=/tmp/lvi-pin-venv
build="$root/build"
while [ $# -gt 0 ]; do
  case "$1" in
    --venv) venv="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "setup_pinocchio.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$(cd "$(dirname "$venv")" 2>/dev/null && pwd)/" in
  "$root"/*) echo "setup_pinocchio.sh: the venv must be outside the repository" >&2; exit 2 ;;
esac
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install --quiet 'pin==4.1.0'
prefix="$("$venv/bin/python" -c 'import sysconfig, os; print(os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix"))')"
[ -f "$prefix/lib/cmake/pinocchio/pinocchioConfig.cmake" ] || { echo "setup_pinocchio.sh: no pinocchioConfig.cmake under $prefix" >&2; exit 1; }
cmake -S "$root" -B "$build" -DLVI_PINOCCHIO_PREFIX="$prefix" > /dev/null
ninja -C "$build" bench_model lvi_model_cli
# The same model through Pinocchio's URDF reader (Python) and lvi_model (C++).
"$venv/bin/python" - "$root/models/panda/panda.urdf" "$build/tools/lvi_model/lvi_model" <<'PY'
import json, subprocess, sys
import numpy as np
import pinocchio as pin
urdf, cli = sys.argv[1], sys.argv[2]
# The shipped Panda's finger joints are fixed (models/panda/README.md): 7 joints in both readers.
model = pin.buildModelFromUrdf(urdf)
data = model.createData()
fid = model.getFrameId("panda_hand_tcp")
rng = np.random.default_rng(7)
worst = [0.0, 0.0, 0.0]
for _ in range(5):
    q = model.lowerPositionLimit + (model.upperPositionLimit - model.lowerPositionLimit) * rng.uniform(0.1, 0.9, 7)
    v = rng.uniform(-1, 1, 7)
    pin.computeAllTerms(model, data, q, v)
    pin.updateFramePlacements(model, data)
    M = np.triu(data.M) + np.triu(data.M, 1).T
    J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
    out = json.loads(subprocess.check_output([cli, "--urdf", urdf, "--frame", "panda_hand_tcp",
        "--q", ",".join(repr(float(x)) for x in q), "--qd", ",".join(repr(float(x)) for x in v)]))
    worst[0] = max(worst[0], np.abs(M - np.array(out["H"])).max())
    worst[1] = max(worst[1], np.abs(data.nle - np.array(out["c"]) - np.array(out["g"])).max())
    worst[2] = max(worst[2], np.abs(J - np.array(out["J_pose"])).max())
print(f"pinocchio {pin.__version__} URDF reader vs lvi_model: max |dH| {worst[0]:.2e}, "
      f"|d(c+g)| {worst[1]:.2e}, |dJ_pose| {worst[2]:.2e}")
sys.exit(0 if worst[0] < 1e-9 and worst[1] < 1e-8 and worst[2] < 1e-12 else 1)
PY
echo "setup_pinocchio.sh: bench_model built with the Pinocchio comparison ($build/bench/model/bench_model)"
