#!/usr/bin/env bash
# Two builds of the package compared on the QP rows of bench_python.py, in the same minutes:
# `bench_python.py --runs 1 --only qp` run PAIRS times with each build's python/ directory in turn
# (A, B, A, B, ...), one line per process (its overhead medians and the C++ solve's own median),
# then the medians of each build's lines and of the per-pair ratios B / A. Alternating processes
# is what makes a comparison on a shared machine (its speed drifts by 1.5x between minutes; a
# pair's two processes see about the same machine). Not used in CI.
# Usage: bench/python/ab_qp.sh A_PYTHON_DIR B_PYTHON_DIR [PAIRS (default 5)] [--python PY]
#   e.g. bench/python/ab_qp.sh /path/to/main/build/python build/python 5
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
py=/opt/lvictl/bench-venv/bin/python
args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --python) py="$2"; shift 2 ;;
    -h|--help) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "ab_qp.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
if [ "${#args[@]}" -lt 2 ] || [ "${#args[@]}" -gt 3 ]; then
  echo "ab_qp.sh: expected A_PYTHON_DIR B_PYTHON_DIR [PAIRS] (see --help)" >&2
  exit 2
fi
a="${args[0]}"; b="${args[1]}"; pairs="${args[2]:-5}"
for d in "$a" "$b"; do
  [ -d "$d/lvictl" ] || { echo "ab_qp.sh: no lvictl package in '$d'" >&2; exit 2; }
done
case "$pairs" in ''|*[!0-9]*|0) echo "ab_qp.sh: PAIRS must be a positive integer, got '$pairs'" >&2; exit 2 ;; esac
lines="$(mktemp)"
trap 'rm -f "$lines"' EXIT
# The three medians of one process: QpSolver.solve's and solve_qp's overhead, the C++ solve.
one() {
  PYTHONPATH="$2" "$py" "$here/bench_python.py" --runs 1 --only qp | awk -v tag="$1" '
    /^  lvictl.QpSolver.solve / { s = $(NF-2) }
    /^  lvictl.solve_qp / { q = $(NF-2) }
    /^  C\+\+ solve/ { c = $(NF-2) }
    END { if (s == "" || q == "" || c == "") exit 1; print tag, s, q, c }'
}
printf '%-4s %-24s %-24s %s\n' build "QpSolver.solve overhead" "solve_qp overhead" "C++ solve (us, medians)"
for i in $(seq "$pairs"); do
  for tag in A B; do
    dir="$a"; [ "$tag" = B ] && dir="$b"
    one "$tag" "$dir" | tee -a "$lines" | awk '{ printf "%-4s %-24s %-24s %s\n", $1, $2, $3, $4 }'
  done
done
"$py" - "$lines" <<'PY'
import statistics as st, sys
rows = [l.split() for l in open(sys.argv[1])]
col = {t: [[float(v) for v in r[1:]] for r in rows if r[0] == t] for t in "AB"}
for k, name in enumerate(("QpSolver.solve overhead", "solve_qp overhead", "C++ solve")):
    a, b = [r[k] for r in col["A"]], [r[k] for r in col["B"]]
    ratios = [y / x for x, y in zip(a, b)]
    print(f"{name}: A {st.median(a):.2f} us, B {st.median(b):.2f} us (medians of {len(a)}); "
          f"B / A per pair: median {st.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})")
PY
