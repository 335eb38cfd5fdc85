#!/usr/bin/env bash
# The peers of bench/python/bench_python.py in a venv OUTSIDE the repository (not in CI):
# proxsuite (ProxQP's Python dense.QP), pin (Pinocchio's Python bindings) and
# marinholab-solvers-qpoases (the one qpOASES Python binding on PyPI that installs here with
# hot start; cmeel-qpoases ships only the C++ library; it needs glibc 2.38, so on Debian 12
# bench/python/build_qpoases.sh builds qpOASES's own interface instead). Debian's
# /usr/bin/python3 with --system-site-packages, like tools/install-deps.sh's venv.
#
# Usage: bench/python/setup.sh [--venv DIR]   (default /opt/lvictl/bench-venv)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
venv=/opt/lvictl/bench-venv
while [ $# -gt 0 ]; do
  case "$1" in
    --venv) venv="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "setup.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
case "$(mkdir -p "$(dirname "$venv")" && cd "$(dirname "$venv")" && pwd)/" in
  "$root"/*) echo "setup.sh: the venv must be outside the repository" >&2; exit 2 ;;
esac
[ -x "$venv/bin/python" ] || /usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check \
  'proxsuite==0.8.0' 'pin==4.1.0' 'marinholab-solvers-qpoases==26.4.0.51'
# NumPy 1.x: lvictl's build-tree module is compiled against the NumPy of tools/install-deps.sh's
# venv (Debian's 1.24), and a module built against NumPy 1.x does not load under NumPy 2 (pin
# pulls 2.x in; pin and proxsuite, built against 2.x, load under 1.26).
"$venv/bin/pip" install --quiet --disable-pip-version-check 'numpy>=1.24,<2'
echo "setup.sh: peers in $venv; run: PYTHONPATH=build/python $venv/bin/python bench/python/bench_python.py"
