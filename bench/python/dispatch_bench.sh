#!/usr/bin/env bash
# The Python-call dispatch alone (bench/python/dispatch_bench.cc): an empty ten-parameter
# nanobind function (QpSolver.solve's / solve_qp's shape: nanobind's general dispatcher), an
# empty six-parameter one (its simple path) and an empty METH_FASTCALL C function, each called
# with six NumPy arrays; median and p99 of 2000 batches of 50 calls, in ns per call.
# Builds the module in a temporary directory against the venv's nanobind (not part of the CMake
# tree, not in CI). Usage: bench/python/dispatch_bench.sh [--python PY] (default /opt/lvictl/venv/bin/python)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
py=/opt/lvictl/venv/bin/python
while [ $# -gt 0 ]; do
  case "$1" in
    --python) py="$2"; shift 2 ;;
    -h|--help) sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "dispatch_bench.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
cat > "$tmp/CMakeLists.txt" <<CMAKE
cmake_minimum_required(VERSION 3.18)
project(dispatch_bench CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(nanobind CONFIG REQUIRED)
nanobind_add_module(dispatch_bench NB_STATIC "$here/dispatch_bench.cc")
CMAKE
cmake -S "$tmp" -B "$tmp/build" -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE="$py" \
  -Dnanobind_ROOT="$("$py" -m nanobind --cmake_dir)" > "$tmp/cmake.log" 2>&1 || { cat "$tmp/cmake.log"; exit 1; }
cmake --build "$tmp/build" -j 2 > "$tmp/build.log" 2>&1 || { cat "$tmp/build.log"; exit 1; }
PYTHONPATH="$tmp/build" "$py" - <<'PY'
import time
import numpy as np
import dispatch_bench as d
a = (np.eye(6), np.zeros(6), np.ones((3, 6)), np.zeros(3), -np.ones(6), np.ones(6))
ns = time.perf_counter_ns
def bench(f, batches=2000, per=50):
    t = []
    for _ in range(batches):
        t0 = ns()
        for _ in range(per):
            f(*a)
        t.append((ns() - t0) / per)
    return np.median(t), np.percentile(t, 99)
rows = [("nanobind, 10 parameters (general dispatcher)", d.nb_args10), ("nanobind, 6 parameters (simple path)", d.nb_args6),
        ("METH_FASTCALL | METH_KEYWORDS", d.fast_args10), ("loop alone (a Python lambda)", lambda *x: None)]
for _ in range(2):  # warm-up round, then the measured one
    res = [(name, *bench(f)) for name, f in rows]
for name, med, p99 in res:
    print(f"{name:46s} median {med:6.0f} ns   p99 {p99:6.0f} ns")
PY
