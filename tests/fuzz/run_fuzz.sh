#!/usr/bin/env bash
# Builds the libFuzzer targets in a separate clang build directory (ASan + UBSan) and fuzzes each
# for a fixed time, starting from the committed corpus (tests/fuzz/corpus/<target>, read-only:
# new inputs go to a scratch copy). Exit status: 0 when no target crashed, 1 on a crash (the
# reproducer is in BUILD/artifacts/<target>/), 2 on bad usage, 77 when clang/libFuzzer is missing.
#
# Usage: tests/fuzz/run_fuzz.sh [--seconds S] [--opt N] [--build DIR] [--targets "a b"] [--long] [--merge]
#   --seconds S   fuzzing time per target (default 40; ctest fuzz_libfuzzer: LVI_FUZZ_SECONDS)
#   --opt N       optimisation level of the clang build, 0-3 (default 1; ctest: LVI_FUZZ_OPT,
#                 0 in CI, where the build costs more than the 10 s of fuzzing it serves)
#   --long        opt-in long run: 600 s per target
#   --build DIR   clang build directory (default: build/fuzz-clang)
#   --targets L   subset of: plant_command controller_state logger scenario plant_config urdf
#   --merge       merge the new interesting inputs into the committed corpus (minimised)
#   -h, --help    this text
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
seconds=40
opt=1
build="$root/build/fuzz-clang"
targets="plant_command controller_state logger scenario plant_config urdf"
merge=0
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --seconds) [[ "${2:-}" =~ ^[0-9]+$ ]] || { echo "run_fuzz.sh: --seconds needs a whole number" >&2; exit 2; }
               seconds="$2"; shift 2 ;;
    --opt) [[ "${2:-}" =~ ^[0-3]$ ]] || { echo "run_fuzz.sh: --opt needs 0, 1, 2 or 3" >&2; exit 2; }
           opt="$2"; shift 2 ;;
    --long) seconds=600; shift ;;
    --build) [ -n "${2:-}" ] || { echo "run_fuzz.sh: --build needs a value" >&2; exit 2; }
             build="$2"; shift 2 ;;
    --targets) [ -n "${2:-}" ] || { echo "run_fuzz.sh: --targets needs a value" >&2; exit 2; }
               targets="$2"; shift 2 ;;
    --merge) merge=1; shift ;;
    *) echo "run_fuzz.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
cxx="$(command -v clang++ || command -v clang++-14 || true)"
cc="$(command -v clang || command -v clang-14 || true)"
if [ -z "$cxx" ] || [ -z "$cc" ]; then echo "run_fuzz.sh: clang not installed; skipping" >&2; exit 77; fi
if ! echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long){return 0;}' |
     "$cxx" -x c++ -fsanitize=fuzzer -o /dev/null - 2>/dev/null; then
  echo "run_fuzz.sh: libFuzzer not available (libclang-rt-14-dev); skipping" >&2; exit 77
fi
# Build type "None": no per-configuration flags, so these are the flags (RelWithDebInfo used to
# append -O2 -g, which overrode the -O1 asked for here). -O0 compiles in about half the time of
# -O1 and runs the targets more slowly. NDEBUG as
# before; line tables are enough for symbolised ASan/UBSan stack traces.
flags="-O$opt -gline-tables-only -DNDEBUG -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link"
echo "run_fuzz.sh: configuring $build (clang -O$opt, ASan+UBSan)"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_C_COMPILER="$cc" \
  -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" -DLVI_FUZZ=ON \
  -DLVI_WERROR=OFF >"$build.configure.log" 2>&1 || { echo "run_fuzz.sh: configure failed:" >&2; tail -20 "$build.configure.log" >&2; exit 1; }
bins=()
for t in $targets; do bins+=("fuzz_$t"); done
echo "run_fuzz.sh: building ${bins[*]}"
cmake --build "$build" --target "${bins[@]}" -j "${LVI_JOBS:-2}" >"$build.build.log" 2>&1 ||
  { echo "run_fuzz.sh: build failed:" >&2; tail -30 "$build.build.log" >&2; exit 1; }

export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:allocator_may_return_null=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LCM_DEFAULT_URL="memq://"
failed=()
for t in $targets; do
  work="$build/corpus-work/$t"; art="$build/artifacts/$t"
  rm -rf "$work"; mkdir -p "$work" "$art"
  cp -r "$here/corpus/$t/." "$work/"
  echo "run_fuzz.sh: fuzz_$t for $seconds s"
  log="$build/fuzz_$t.log"
  # A fixed seed: a run that finds something can be repeated exactly (LVI_FUZZ_SEED overrides).
  if "$build/tests/fuzz/fuzz_$t" -seed="${LVI_FUZZ_SEED:-1}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
       -malloc_limit_mb=1024 -max_len=16384 -close_fd_mask=3 -print_final_stats=1 \
       -artifact_prefix="$art/" "$work" >"$log" 2>&1; then
    echo "run_fuzz.sh: fuzz_$t: $(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}') runs, no crash"
  else
    echo "run_fuzz.sh: fuzz_$t: CRASH (see $log, reproducer in $art/)" >&2
    grep -E "ERROR|SUMMARY|==[0-9]+==|Test unit written" "$log" | head -8 >&2
    failed+=("$t")
  fi
  if [ "$merge" -eq 1 ]; then
    "$build/tests/fuzz/fuzz_$t" -merge=1 -close_fd_mask=3 "$here/corpus/$t" "$work" >/dev/null 2>&1 || true
  fi
done
if [ ${#failed[@]} -gt 0 ]; then echo "run_fuzz.sh: crashes in: ${failed[*]}" >&2; exit 1; fi
echo "run_fuzz.sh: no crashes"
