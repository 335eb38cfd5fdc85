#!/usr/bin/env bash
# `pip install .` from the source tree into a fresh virtual environment (Debian's python3), then
# an example run from outside the tree: the package installs and works on its own (docs/PYTHON.md).
# Minutes (it compiles the C++ tree again): registered only with -DLVI_PYTHON_INSTALL_TEST=ON
# (tools/test.sh --full). Usage: pip_install_test.sh SOURCE_DIR
set -euo pipefail
src="$1"
work="$(mktemp -d /tmp/lvictl-pip.XXXXXX)"
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q --disable-pip-version-check "$src" 2>&1 | tail -20
cd "$work"
out="$("$work/venv/bin/python" "$src/examples/solve_qp.py")"
echo "$out"
case "$out" in
  "status=solved iterations="*) ;;
  *) echo "pip_install_test: unexpected output" >&2; exit 1 ;;
esac
"$work/venv/bin/python" -c "import lvictl, os; m = lvictl.Model('panda'); assert m.nq == 7; \
assert os.path.isdir(os.path.join(os.path.dirname(lvictl.__file__), 'data', 'scenarios')); \
r = lvictl.simulate(lvictl.Scenario('paper'), until=0.5); assert r.completed; print('pip_install_test: ok')"
