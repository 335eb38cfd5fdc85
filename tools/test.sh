#!/usr/bin/env bash
# Installs dependencies, builds lvictl and runs the whole test suite through ctest, then checks
# what ran: every registered test must have run and passed (a skip is a failure: ctest counts
# SKIP_RETURN_CODE and GTEST_SKIP as success, this script does not), and at least as many tests
# as the suite declares in tests/MIN_TEST_COUNT must have run (checked from ctest's JUnit output
# by tests/check_junit.py). Exit status is non-zero on any failure.
#
# Usage: tools/test.sh [--full] [extra ctest args]
#   --full   also the long variants: libFuzzer for LVI_FUZZ_FULL_SECONDS per target (default
#            300, clang build at -O1) instead of LVI_FUZZ_SECONDS (default 10, -O0), and the
#            10-minute real-time soak (tools/fault/soak.sh --netns), the transport attack
#            with one million distinct channel names (tests/fault/wire_attack_test.sh realtime
#            BUILD --full; ctest's fault_wire_attack sends 200 000), and python_pip_install
#            (pip install . into a fresh venv, then an example; docs/PYTHON.md), and the
#            benchmarks (bench/): no test runs them, so the default run does not build them
#            (about 75 s of a 2-core build; every other build, `cmake -B build`, has them on)
#   extra ctest args (e.g. -R fault_) select a subset; the declared minimum is then not checked,
#   but every selected test must still run and pass.
# Environment: LVI_BUILD_DIR (default ./build), LVI_JOBS (default nproc: build jobs),
# LVI_CTEST_JOBS (default LVI_JOBS + 1: tests at once; the real-time runs, one at a time under
# the lvi_realtime lock, sleep most of each period, and a core idled beside them), CI (non-empty:
# -DLVI_WERROR=ON).
#
# Tests labelled "netns" create network namespaces and need root: when this script runs
# as a normal user they are run through sudo.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"
build="${LVI_BUILD_DIR:-$root/build}"
jobs="${LVI_JOBS:-$(nproc)}"
ctest_jobs="${LVI_CTEST_JOBS:-$((jobs + 1))}"

full=0
ctest_args=()
for a in "$@"; do
  case "$a" in
    --full) full=1 ;;
    -h|--help) sed -n '2,25p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) ctest_args+=("$a") ;;
  esac
done

"$here/install-deps.sh"

werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi   # CI builds are -Werror
fuzz_seconds="${LVI_FUZZ_SECONDS:-10}"; fuzz_opt=0; pip_test=OFF; bench=OFF
if [ "$full" -eq 1 ]; then fuzz_seconds="${LVI_FUZZ_FULL_SECONDS:-300}"; fuzz_opt=1; pip_test=ON; bench=ON; fi

echo "test.sh: configuring $build (LVI_WERROR=$werror, $fuzz_seconds s of libFuzzer per target at -O$fuzz_opt, benchmarks $bench)"
# Tests and Java on (a build directory that tools/demo.sh configured has tests, benchmarks and Java
# off); the benchmarks only with --full.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLVI_WERROR="$werror" \
  -DLVI_BUILD_TESTS=ON -DLVI_BUILD_BENCH="$bench" -DLVI_BUILD_JAVA=ON \
  -DLVI_FUZZ_SECONDS="$fuzz_seconds" -DLVI_FUZZ_OPT="$fuzz_opt" -DLVI_PYTHON_INSTALL_TEST="$pip_test"
echo "test.sh: building"
cmake --build "$build" -j "$jobs"

min_count="$(grep -v '^#' "$root/tests/MIN_TEST_COUNT" | tr -dc '0-9')"
[ -n "$min_count" ] || { echo "test.sh: tests/MIN_TEST_COUNT holds no number" >&2; exit 2; }

cd "$build"
rm -f junit-*.xml
# Number of tests registered for a selection (ctest -N).
registered() { ctest -N "$@" | sed -n 's/^Total Tests: \([0-9]*\)$/\1/p'; }
rc=0
if [ "$(id -u)" -eq 0 ]; then
  total="$(registered "${ctest_args[@]}")"
  ctest --output-on-failure --no-tests=error -j "$ctest_jobs" --output-junit "$build/junit-all.xml" \
    "${ctest_args[@]}" || rc=$?
else
  total=$(( $(registered -LE netns "${ctest_args[@]}") + $(registered -L netns "${ctest_args[@]}") ))
  ctest --output-on-failure --no-tests=error -j "$ctest_jobs" -LE netns --output-junit "$build/junit-user.xml" \
    "${ctest_args[@]}" || rc=$?
  if [ "$(registered -L netns "${ctest_args[@]}")" -gt 0 ]; then
    echo "test.sh: running the network-namespace tests through sudo"
    sudo ctest --output-on-failure --no-tests=error -L netns --output-junit "$build/junit-netns.xml" \
      "${ctest_args[@]}" || rc=$?
  fi
fi

min_arg=("--min" "$min_count")
if [ ${#ctest_args[@]} -gt 0 ]; then min_arg=(); fi   # a selection: no declared minimum
python3 "$root/tests/check_junit.py" --registered "$total" "${min_arg[@]}" "$build"/junit-*.xml || rc=1

if [ "$full" -eq 1 ]; then
  echo "test.sh: --full: the 10-minute real-time soak (tools/fault/soak.sh --netns)"
  soak=("$root/tools/fault/soak.sh" --netns --build "$build")
  if [ "$(id -u)" -ne 0 ]; then soak=(sudo "${soak[@]}"); fi
  "${soak[@]}" || rc=1
  echo "test.sh: --full: the transport attack with one million channel names (tests/fault/wire_attack_test.sh)"
  names=("$root/tests/fault/wire_attack_test.sh" realtime "$build" --full)
  if [ "$(id -u)" -ne 0 ]; then names=(sudo "${names[@]}"); fi
  "${names[@]}" || rc=1
fi

if [ "$rc" -ne 0 ]; then echo "test.sh: FAILED" >&2; else echo "test.sh: all tests ran and passed"; fi
exit "$rc"
