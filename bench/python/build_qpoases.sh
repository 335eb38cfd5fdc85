#!/usr/bin/env bash
# qpOASES's own Python interface (interfaces/python of coin-or/qpOASES, Cython) built from a
# source checkout into the bench venv, for bench/python/bench_python.py: PyPI has no qpOASES
# sdist and its one wheel (marinholab-solvers-qpoases) needs glibc 2.38 (Debian 12 has 2.36).
# Nothing of it enters the repository: the checkout and the build stay where you put them.
#
# Usage: bench/python/build_qpoases.sh QPOASES_SOURCE_DIR [--venv DIR]   (default /opt/lvictl/bench-venv)
#   e.g. git clone https://github.com/coin-or/qpOASES /tmp/qpOASES && bench/python/build_qpoases.sh /tmp/qpOASES
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
venv=/opt/lvictl/bench-venv
src=""
while [ $# -gt 0 ]; do
  case "$1" in
    --venv) venv="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "build_qpoases.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
    *) src="$1"; shift ;;
  esac
done
[ -n "$src" ] && [ -f "$src/interfaces/python/qpoases.pyx" ] || {
  echo "build_qpoases.sh: expected a qpOASES source checkout (with interfaces/python), got '$src'" >&2; exit 2; }
src="$(cd "$src" && pwd)"
case "$src/" in "$root"/*) echo "build_qpoases.sh: the checkout must be outside the repository" >&2; exit 2 ;; esac
[ -x "$venv/bin/python" ] || { echo "build_qpoases.sh: no $venv (run bench/python/setup.sh first)" >&2; exit 2; }
# The library, position-independent, with the integer width interfaces/python/setup.py compiles
# the interface with (long), where setup.py looks for it (<src>/bin).
cmake -S "$src" -B "$src/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_POSITION_INDEPENDENT_CODE=ON \
  -DBUILD_SHARED_LIBS=OFF -DCMAKE_CXX_FLAGS="-D__USE_LONG_INTEGERS__ -D__USE_LONG_FINTS__ -D__NO_COPYRIGHT__" >/dev/null
cmake --build "$src/build" -j2 --target qpOASES
mkdir -p "$src/bin"
cp "$(find "$src/build" -name 'libqpOASES.a' | head -1)" "$src/bin/"
"$venv/bin/pip" install --quiet --disable-pip-version-check 'cython>=3,<4'
# Against the venv's numpy (1.x, setup.sh), so no build isolation.
rm -rf "$src/interfaces/python/build"  # a module linked against an earlier build of the library
"$venv/bin/pip" install --quiet --disable-pip-version-check --no-build-isolation "$src/interfaces/python"
"$venv/bin/python" -c "import qpoases; print('build_qpoases.sh: qpoases', qpoases.__file__)"
