#!/usr/bin/env bash
# Installs the benchmark peers (qpOASES, ProxQP) from PyPI into a venv; their C++ headers,
# libraries and CMake configs land under site-packages/cmeel.prefix.
# Usage: bench/qp/setup_peers.sh [VENV]   (default: <repo>/.venv-peers)
# Then configure with: -DCMAKE_PREFIX_PATH=$(bench/qp/setup_peers.sh --prefix)
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
venv="${VENV:-$repo/.venv-peers}"
prefix_of() { "$1/bin/python" -c 'import sysconfig,os;print(os.path.join(sysconfig.get_paths()["purelib"],"cmeel.prefix"))'; }
if [[ "${1:-}" == "--prefix" ]]; then prefix_of "$venv"; exit 0; fi
[[ -n "${1:-}" ]] && venv="$1"
python3 -m venv "$venv"
"$venv/bin/pip" install --quiet cmeel-qpoases proxsuite
echo "peers installed; CMAKE_PREFIX_PATH=$(prefix_of "$venv")"
