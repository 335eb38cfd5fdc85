#!/usr/bin/env bash
# `pip install .` from the source tree into a fresh virtual environment (Debian's python3), then
# the examples run from outside the tree, paper_fig3.py giving its figure: the package installs
# and works on its own (docs/PYTHON.md, issue 21's "done when").
# Minutes (it compiles the C++ tree again): registered only with -DLVI_PYTHON_INSTALL_TEST=ON
# (tools/test.sh --full). Usage: pip_install_test.sh SOURCE_DIR
set -euo pipefail
src="$1"
work="$(mktemp -d /tmp/lvictl-pip.XXXXXX)"
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -m venv "$work/venv"
start=$SECONDS
"$work/venv/bin/pip" install -q --disable-pip-version-check "$src" 2>&1 | tail -20
echo "pip_install_test: pip install took $((SECONDS - start)) s"
cd "$work"
start=$SECONDS
"$work/venv/bin/python" "$src/examples/paper_fig3.py" --out "$work/fig3.png"
head -c 8 "$work/fig3.png" | od -An -c | grep -q 'P   N   G' || { echo "pip_install_test: no PNG" >&2; exit 1; }
[ "$(stat -c %s "$work/fig3.png")" -gt 50000 ] || { echo "pip_install_test: PNG too small" >&2; exit 1; }
echo "pip_install_test: paper_fig3.py took $((SECONDS - start)) s"
out="$("$work/venv/bin/python" "$src/examples/solve_qp.py")"
echo "$out"
case "$out" in
  "status=solved iterations="*) ;;
  *) echo "pip_install_test: unexpected output" >&2; exit 1 ;;
esac
"$work/venv/bin/python" -c "import lvictl, os; m = lvictl.Model('panda'); assert m.nq == 7; \
assert os.path.isdir(os.path.join(os.path.dirname(lvictl.__file__), 'data', 'scenarios')); \
r = lvictl.simulate(lvictl.Scenario('paper'), until=0.5); assert r.completed; print('pip_install_test: ok')"
