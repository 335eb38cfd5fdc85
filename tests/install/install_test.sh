#!/usr/bin/env bash
# cmake --install into a temporary prefix, move the prefix (nothing may depend on where it was
# installed), then: the promised files are there; no binary holds a path of the source tree; the
# installed lvi_sim runs the scenario named "paper" from another directory; and a one-file project
# outside the tree (tests/install/consumer) finds the package with find_package(lvictl), links the
# model, the QP schemes and solver and the controller core, and its run passes.
# Runs from a temporary directory, so nothing is found through the working directory.
# The consumer run (install_consumer_test) leaves its moved prefix in BUILD_DIR/install_test/prefix
# for the examples (a ctest fixture). With a fifth argument "examples" (install_examples_test): no
# install; examples/ is configured out of tree against that prefix (-DCMAKE_PREFIX_PATH), built
# into BUILD_DIR/install_test/examples (no include path into the source tree outside examples/),
# and examples/embed_step runs the installed paper scenario (its own exit status: completed
# within 1e-4 m, no fallback, no allocation in the callback); the bridge is run by
# bridge_netns_test.sh.
# With a fifth argument "launch" (install_launch_netns_test, root): instead of the consumer, the
# installed share/lvictl/tools/launch.sh (no build tree beside it: it must find PREFIX/bin) prints
# its --help and runs a short lockstep task over UDP multicast inside its own network namespace
# (--netns); exit 77 (skipped) when not root.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR CMAKE GENERATOR [consumer|examples|launch]
set -euo pipefail
build=$1 src=$2 cmake=$3 generator=$4 what=${5:-consumer}
if [ "$what" = launch ] && [ "$(id -u)" -ne 0 ]; then echo "install_test: launch needs root (netns): skipped"; exit 77; fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install_test: FAIL: $*" >&2; exit 1; }
kept=$build/install_test
launcher=()
if command -v ccache > /dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi

if [ "$what" = examples ]; then
  p=$kept/prefix ex=$kept/examples
  [ -f "$p/lib/cmake/lvictl/lvictlConfig.cmake" ] || fail "no installed prefix in $p (install_consumer_test first)"
  rm -rf "$ex"
  "$cmake" -S "$src/examples" -B "$ex" -G "$generator" -DCMAKE_PREFIX_PATH="$p" \
    -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON "${launcher[@]}" > "$tmp/ex.log" 2>&1 \
    || { cat "$tmp/ex.log"; fail "configure examples/"; }
  "$cmake" --build "$ex" > "$tmp/ex_build.log" 2>&1 || { cat "$tmp/ex_build.log"; fail "build examples/"; }
  # Nothing from the source tree but examples/ itself: every include path is the prefix's or the system's.
  # (The prefix may lie inside the source tree: the build directory often does.)
  if grep -o -e "-I *$src[^ \"]*" -e "-isystem *$src[^ \"]*" "$ex/compile_commands.json" |
       grep -v -e "$src/examples" -e "$p/"; then
    fail "an example includes from the source tree"
  fi
  out=$(cd "$tmp" && LVI_DATA_DIR="$p/share/lvictl" "$ex/embed_step" "$p/share/lvictl/scenarios/paper.toml") \
    || fail "embed_step: $out"
  echo "$out"
  echo "install_test: examples ok"
  exit 0
fi

"$cmake" --install "$build" --prefix "$tmp/prefix" > "$tmp/install.log" || { cat "$tmp/install.log"; fail "cmake --install"; }
if [ "$what" = launch ]; then
  mv "$tmp/prefix" "$tmp/moved"
  p=$tmp/moved
else
  rm -rf "$kept"; mkdir -p "$kept"
  mv "$tmp/prefix" "$kept/prefix"
  p=$kept/prefix
fi

for f in bin/lvi_controller bin/lvi_plant bin/lvi_logger bin/lvi_sim bin/lvi_model bin/lvi_qp \
         bin/lvi_keygen bin/lvi_fault \
         share/lvictl/models/puma560/puma560.urdf share/lvictl/scenarios/paper.toml \
         share/lvictl/config/plant.toml share/lvictl/java/lvi_lcmtypes.jar share/lvictl/tools/launch.sh \
         lib/liblvi_model.a lib/liblvi_qp.a lib/liblvi_control.a \
         lib/liblvi_robot_core.a lib/liblvi_robot_side.a lib/liblvi_wire_view.a lib/liblvi_wire_auth.a \
         include/lvictl/plant/plant_lcm.h include/lvictl/lvi/joint_state_t.hpp include/lvictl/lvi/wire_view.h \
         include/lvictl/model/arm_model.h include/lvictl/qp/schemes.h \
         include/lvictl/controller/control/controller.h \
         lib/cmake/lvictl/lvictlConfig.cmake lib/cmake/lvictl/lvictlConfigVersion.cmake \
         lib/cmake/lvictl/lvictlTargets.cmake; do
  [ -e "$p/$f" ] || fail "not installed: $f"
done

for b in "$p"/bin/*; do
  if grep -qaF -e "$src/models" -e "$src/scenarios" "$b"; then fail "$b holds a source-tree path"; fi
done

out=$(cd "$tmp" && env -u LVI_DATA_DIR "$p/bin/lvi_sim" --scenario paper --until 0.02 --quiet) \
  || fail "installed lvi_sim --scenario paper"
case "$out" in *"scenario=paper"*"completed=yes"*) ;; *) fail "lvi_sim: $out" ;; esac
(cd "$tmp" && env -u LVI_DATA_DIR "$p/bin/lvi_model" --q 0,0,0,0,0,0 > /dev/null) \
  || fail "installed lvi_model with its default URDF"

if [ "$what" = launch ]; then
  launch=$p/share/lvictl/tools/launch.sh
  help=$(cd "$tmp" && env -u LVI_BUILD_DIR "$launch" --help) || fail "installed launch.sh --help"
  case "$help" in *"--no-rt"*) ;; *) fail "launch.sh --help: $help" ;; esac
  # A 0.5 s task in lockstep, as fast as it runs: the installed paper scenario (in a copy) with
  # its line scaled by (0.5 / 10)^2, so that its accelerations stay the paper's (tests/node's
  # ShortScenario). Its relative urdf resolves in the installed data directory (common/paths;
  # launch.sh likewise).
  sed -e 's/^duration = .*/duration = 0.5/' -e 's/^hold = .*/hold = 0.1/' \
      -e 's/^delta = .*/delta = [-0.002, 0.002, 0.0]/' \
      "$p/share/lvictl/scenarios/paper.toml" > "$tmp/short.toml"
  (cd "$tmp" && env -u LVI_BUILD_DIR -u LVI_DATA_DIR timeout 60 "$launch" --netns --mode lockstep --no-rt \
     --scenario "$tmp/short.toml" --scheme mtn --timeout 30 --quiet --out "$tmp/run") > "$tmp/launch.log" 2>&1 \
    || { cat "$tmp/launch.log"; fail "installed launch.sh lockstep run"; }
  grep -q '"completed": *true' "$tmp/run/summary.json" || { cat "$tmp/launch.log"; fail "summary: not completed"; }
  echo "install_test: launch ok"
  exit 0
fi

"$cmake" -S "$src/tests/install/consumer" -B "$tmp/consumer" -G "$generator" \
  -DCMAKE_PREFIX_PATH="$p" "${launcher[@]}" > "$tmp/consumer.log" 2>&1 \
  || { cat "$tmp/consumer.log"; fail "configure the consumer"; }
"$cmake" --build "$tmp/consumer" > "$tmp/consumer_build.log" 2>&1 \
  || { cat "$tmp/consumer_build.log"; fail "build the consumer"; }
# The consumer's binary is not under the prefix: it names the data directory by $LVI_DATA_DIR
# (common/paths), which the scenario's relative URDF path then resolves against.
out=$(cd "$tmp" && LVI_DATA_DIR="$p/share/lvictl" "$tmp/consumer/consumer" "$p/share/lvictl") \
  || fail "the consumer's run: $out"
echo "$out"
case "$out" in *"urdf $p/share/lvictl/models/puma560/puma560.urdf"*) ;; *) fail "scenario URDF not from the prefix" ;; esac
echo "install_test: ok"
