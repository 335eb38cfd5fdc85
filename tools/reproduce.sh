#!/usr/bin/env bash
# Regenerates the paper reproduction: runs every scheme on every scenario through lvi_sim,
# draws the figures and writes docs/RESULTS.md (both generated; never edit them by hand).
#
# Usage: tools/reproduce.sh [options]
#   --build DIR       configured build directory (default: $LVI_BUILD_DIR or ./build); the
#                     script builds lvi_sim and lvi_model in it, and fails if it is missing
#   --runs DIR        where the raw runs go (default: BUILD/reproduce): DIR/<scenario>/<scheme>/
#                     summary.json and ticks.csv
#   --scenarios LIST  comma-separated scenario names in scenarios/ (default: paper,paper_exact,tool,tool_exact,limits)
#   --docs DIR        output folder for RESULTS.md and figures/ (default: docs)
#   --timing-runs N   extra runs of every scheme on the timing scenario, for solve-time medians
#                     over several runs (default: 3; 0 = none)
#   --timing-scenario NAME  scenario of those runs (default: paper)
#   --no-build        do not run cmake --build (the binaries must exist)
#   --no-view         do not write the view pages (docs/results/view_paper_<scheme>.html) and
#                     the screenshots docs/figures/view_*.png (those need chromium)
#   -h, --help        this text
#
# Needs the venv of tools/install-deps.sh (Debian's python3 with matplotlib, numpy and PIL;
# override with $PYTHON) and this build's lvictl package (PYTHONPATH=<build>/python). Takes about three minutes on the 2-core machine. Exit status: 0 on success,
# 1 when a step failed, 2 on bad usage or a missing build directory. A scheme that does not
# complete its task is a result, not a failure.
set -uo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
usage() { sed -n '2,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die_usage() { echo "reproduce.sh: $*" >&2; exit 2; }
fail() { echo "reproduce.sh: $*" >&2; exit 1; }
say() { echo "reproduce.sh: $*"; }

build="${LVI_BUILD_DIR:-$root/build}"
runs=""
scenarios="paper,paper_exact,tool,tool_exact,limits"
docs="$root/docs"
do_build=1
do_view=1
timing_runs=3
timing_scenario="paper"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --build) [[ $# -ge 2 ]] || die_usage "--build needs a directory"; build="$2"; shift 2 ;;
    --runs) [[ $# -ge 2 ]] || die_usage "--runs needs a directory"; runs="$2"; shift 2 ;;
    --scenarios) [[ $# -ge 2 ]] || die_usage "--scenarios needs a list"; scenarios="$2"; shift 2 ;;
    --docs) [[ $# -ge 2 ]] || die_usage "--docs needs a directory"; docs="$2"; shift 2 ;;
    --timing-runs) [[ $# -ge 2 && "$2" =~ ^[0-9]+$ ]] || die_usage "--timing-runs needs a whole number"; timing_runs="$2"; shift 2 ;;
    --timing-scenario) [[ $# -ge 2 ]] || die_usage "--timing-scenario needs a name"; timing_scenario="$2"; shift 2 ;;
    --no-build) do_build=0; shift ;;
    --no-view) do_view=0; shift ;;
    -h|--help) usage; exit 0 ;;
    *) die_usage "unknown argument '$1' (see --help)" ;;
  esac
done
[[ -n "$runs" ]] || runs="$build/reproduce"
python="${PYTHON:-${LVI_VENV:-/opt/lvictl/venv}/bin/python}"  # tools/install-deps.sh makes it

[[ -f "$build/CMakeCache.txt" ]] || die_usage "build directory '$build' is missing or not configured: run cmake -S $root -B $build -G Ninja -DLVI_WERROR=ON first (or pass --build DIR)"
export PYTHONPATH="$build/python${PYTHONPATH:+:$PYTHONPATH}"   # the lvictl package of this build
"$python" -c "import matplotlib, numpy, PIL" 2>/dev/null || die_usage "$python lacks matplotlib/numpy/PIL (Debian: apt-get install python3-matplotlib; tools/install-deps.sh)"
IFS=',' read -r -a names <<< "$scenarios"
for s in "${names[@]}"; do
  [[ -f "$root/scenarios/$s.toml" ]] || die_usage "no scenario file scenarios/$s.toml"
done

start=$(date +%s)
if [[ $do_build -eq 1 ]]; then
  say "building lvi_sim and lvi_model in $build"
  cmake --build "$build" --target lvi_sim lvi_model_cli lvictl_stub -j2 > "$build/reproduce-build.log" 2>&1 \
    || fail "build failed, see $build/reproduce-build.log"
fi
sim="$build/tools/lvi_sim/lvi_sim"
model="$build/tools/lvi_model/lvi_model"
[[ -x "$sim" ]] || fail "missing $sim (build target lvi_sim)"
[[ -x "$model" ]] || fail "missing $model (build target lvi_model_cli)"

for s in "${names[@]}"; do
  rm -rf "${runs:?}/$s"
  mkdir -p "$runs/$s"
  say "scenario $s: every scheme (lvi_sim --all-schemes)"
  "$sim" --scenario "$root/scenarios/$s.toml" --all-schemes --out "$runs/$s" --quiet --no-event-log \
    > "$runs/$s/lvi_sim.txt" 2> "$runs/$s/lvi_sim.err"
  rc=$?
  # 0 = every run completed, 1 = some did not (a measured result); 2 = an error.
  [[ $rc -le 1 ]] || fail "lvi_sim failed on $s (status $rc): $(head -c 300 "$runs/$s/lvi_sim.err")"
  sed 's/^/  /' "$runs/$s/lvi_sim.txt"
done

rm -rf "${runs:?}/timing"
timing_args=()
if [[ $timing_runs -gt 0 ]]; then
  [[ -f "$root/scenarios/$timing_scenario.toml" ]] || die_usage "no scenario file scenarios/$timing_scenario.toml"
  mkdir -p "$runs/timing"
  for k in $(seq 1 "$timing_runs"); do
    say "timing run $k/$timing_runs: $timing_scenario, every scheme"
    "$sim" --scenario "$root/scenarios/$timing_scenario.toml" --all-schemes --json --quiet \
      > "$runs/timing/$timing_scenario.$k.jsonl" 2> "$runs/timing/$timing_scenario.$k.err"
    [[ $? -le 1 ]] || fail "lvi_sim timing run $k failed: $(head -c 300 "$runs/timing/$timing_scenario.$k.err")"
  done
  timing_args=(--timing "$runs/timing")
fi

mkdir -p "$docs/figures"
rm -f "$docs"/figures/*.png
"$python" "$root/tools/plot/plot_figures.py" --runs "$runs" --scenarios "$scenarios" \
  --out "$docs/figures" || fail "plot_figures.py failed"
commit="$(git -C "$root" rev-parse --short HEAD 2>/dev/null || true)"
"$python" "$root/tools/results/make_results.py" --runs "$runs" --scenarios "$scenarios" \
  --figures "$docs/figures" --out "$docs/RESULTS.md" --commit "$commit" \
  --command "tools/reproduce.sh" "${timing_args[@]}" || fail "make_results.py failed"
# The paper run of each of its five QP schemes as a view page (docs/VIEWER.md) at 30 frames per
# second of run time (the page's size: docs/VIEWER.md, "Size"), and a screenshot of one.
if [[ $do_view -eq 1 && ",$scenarios," == *,paper,* ]]; then
  mkdir -p "$docs/results"
  for sch in mtn iwt man mke mvn; do
    "$here/view.sh" --build "$build" --replay "$runs/paper/$sch" --html "$docs/results/view_paper_$sch.html" \
      --fps 30 > /dev/null || fail "view.sh --html failed for paper/$sch"
  done
  say "view pages: $docs/results/view_paper_{mtn,iwt,man,mke,mvn}.html ($(du -ck "$docs"/results/view_paper_*.html | tail -n 1 | cut -f1) KiB)"
  if [[ -x /usr/bin/chromium && -x /usr/bin/chromedriver ]] && "$python" -c "import selenium" 2>/dev/null; then
    "$python" "$root/tools/view/screenshot.py" "$docs/results/view_paper_man.html" "$docs/figures/view_paper_man.png" \
      --t 5 > /dev/null || fail "the view page's screenshot failed"
    # The joint colouring: paper_exact's MTN run drives wrist joint 5 into its hard stop (t ~ 0.9 s).
    if [[ -d "$runs/paper_exact/mtn" ]]; then
      "$here/view.sh" --build "$build" --replay "$runs/paper_exact/mtn" --html "$runs/paper_exact/view_mtn.html" \
        > /dev/null || fail "view.sh --html failed for paper_exact/mtn"
      "$python" "$root/tools/view/screenshot.py" "$runs/paper_exact/view_mtn.html" \
        "$docs/figures/view_paper_exact_limit.png" --t 1.2 > /dev/null || fail "the limit screenshot failed"
    fi
  else
    say "warning: no chromium/chromedriver/selenium (tools/install-deps.sh): docs/figures/view_paper_man.png not made"
  fi
fi
say "done in $(( $(date +%s) - start )) s: $docs/RESULTS.md, $docs/figures/ ($(du -sk "$docs/figures" | cut -f1) KiB), runs in $runs"
