#!/usr/bin/env bash
# A docs page runs as written (docs/YOUR_ARM.md by default; docs/GUIDE.md for guide_doc_netns_test):
# every ```sh block of the page, in order, each in its own `bash -euo pipefail` from the source
# tree with LVI_BUILD_DIR=BUILD_DIR; fails on the first block that fails (and when the page has
# fewer blocks than MIN_BLOCKS, so a block cannot silently disappear). The LCM steps run
# tools/launch.sh --netns: needs root.
# Usage: your_arm_doc_test.sh SOURCE_DIR BUILD_DIR [PAGE MIN_BLOCKS]   (default YOUR_ARM.md 7)
set -uo pipefail
src="$1"
build="$(cd "$2" && pwd)"
page="${3:-YOUR_ARM.md}"
min_blocks="${4:-7}"
[ "$(id -u)" -eq 0 ] || { echo "FAIL: needs root (the page's LCM step uses --netns)"; exit 1; }
out="$(mktemp -d)"
# The files docs/YOUR_ARM.md's blocks write are removed only after that page's run (ctest runs
# both pages' tests under one RESOURCE_LOCK, so they never share /tmp at the same time).
if [ "$page" = YOUR_ARM.md ]; then
  trap 'rm -rf "$out" /tmp/your_arm_model.json /tmp/your_arm_mimic.urdf /tmp/your_arm_err.txt /tmp/your_arm_sim /tmp/your_arm_lcm /tmp/your_arm_rail' EXIT
else
  trap 'rm -rf "$out"' EXIT
fi
# A page may name the binaries as the user's build/ (build/tools/lvi_sim/lvi_sim): that is BUILD_DIR here.
python3 - "$src/docs/$page" "$out" "$min_blocks" "$build" <<'PY' || exit 1
import re, sys
text = open(sys.argv[1]).read()
blocks = re.findall(r"^```sh\n(.*?)^```$", text, flags=re.S | re.M)
for i, b in enumerate(blocks):
    b = re.sub(r"(?<![\w/.$-])build/", sys.argv[4] + "/", b)
    open(f"{sys.argv[2]}/block{i:02d}.sh", "w").write(b)
print(f"{len(blocks)} sh blocks")
if len(blocks) < int(sys.argv[3]):
    sys.exit(f"FAIL: expected at least {sys.argv[3]} sh blocks in {sys.argv[1]}")
PY
cd "$src" || exit 1
for f in "$out"/block*.sh; do
  echo "=== $(basename "$f")"
  sed 's/^/  | /' "$f"
  if ! LVI_BUILD_DIR="$build" timeout 200 bash -euo pipefail "$f"; then
    echo "FAIL: $(basename "$f") of docs/$page"
    exit 1
  fi
done
echo "ok: every sh block of docs/$page ran"
