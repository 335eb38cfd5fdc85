#!/usr/bin/env bash
# See the arm in a browser (docs/VIEWER.md): the live view of a run on the bus, a recorded run's
# replay, or its page as one HTML file. Runs `python -m lvictl.view` with the package of the build
# tree (BUILD/python, the venv's interpreter) or, where there is none, an installed lvictl.
#
# Usage:
#   tools/view.sh [--lcm-url U] [--key-file K | --insecure] [--port 8080] [--host 127.0.0.1] [--scenario S]
#   tools/view.sh --replay RUNDIR [--port 8080] [--host H] [--scenario S] [--fps F] [--key-file K]
#   tools/view.sh --replay RUNDIR --html OUT.html [--scenario S] [--fps F] [--key-file K]
#   --build DIR   build directory (default: $LVI_BUILD_DIR, else the build/ beside tools/)
#   -h, --help    the full option list (python -m lvictl.view --help)
#
# Environment: LVI_VENV (default /opt/lvictl/venv): the interpreter the package is built for.
# Exit status: 0; 2 on bad input (one line on stderr).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build) [ -n "${2:-}" ] || { echo "view.sh: --build needs a value" >&2; exit 2; }; build="$2"; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
py="${LVI_VENV:-/opt/lvictl/venv}/bin/python"
[ -x "$py" ] || py="$(command -v python3)"
if [ -f "$build/python/lvictl/view/__init__.py" ]; then
  export PYTHONPATH="$build/python${PYTHONPATH:+:$PYTHONPATH}"
elif ! "$py" -c "import lvictl.view" 2>/dev/null; then
  echo "view.sh: no lvictl package in $build/python and none installed (build first: cmake --build build)" >&2
  exit 2
fi
exec "$py" -m lvictl.view "${args[@]+"${args[@]}"}"
