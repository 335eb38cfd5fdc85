#!/usr/bin/env bash
# docs/YOUR_ARM.md runs as written: every ```sh block of the page, in order, each in its own
# `bash -euo pipefail` from the source tree with LVI_BUILD_DIR=BUILD_DIR; fails on the first
# block that fails (and when the page has fewer blocks than it had when this test was written,
# so a block cannot silently disappear). The LCM step runs tools/launch.sh --netns: needs root.
# Usage: your_arm_doc_test.sh SOURCE_DIR BUILD_DIR
set -uo pipefail
src="$1"
build="$(cd "$2" && pwd)"
[ "$(id -u)" -eq 0 ] || { echo "FAIL: needs root (the page's LCM step uses --netns)"; exit 1; }
out="$(mktemp -d)"
trap 'rm -rf "$out" /tmp/your_arm_model.json /tmp/your_arm_mimic.urdf /tmp/your_arm_err.txt /tmp/your_arm_sim /tmp/your_arm_lcm /tmp/your_arm_rail' EXIT
python3 - "$src/docs/YOUR_ARM.md" "$out" <<'PY' || exit 1
import re, sys
text = open(sys.argv[1]).read()
blocks = re.findall(r"^```sh\n(.*?)^```$", text, flags=re.S | re.M)
for i, b in enumerate(blocks):
    open(f"{sys.argv[2]}/block{i:02d}.sh", "w").write(b)
print(f"{len(blocks)} sh blocks")
if len(blocks) < 7:
    sys.exit("FAIL: expected at least 7 sh blocks in docs/YOUR_ARM.md")
PY
cd "$src" || exit 1
for f in "$out"/block*.sh; do
  echo "=== $(basename "$f")"
  sed 's/^/  | /' "$f"
  if ! LVI_BUILD_DIR="$build" timeout 200 bash -euo pipefail "$f"; then
    echo "FAIL: $(basename "$f") of docs/YOUR_ARM.md"
    exit 1
  fi
done
echo "ok: every sh block of docs/YOUR_ARM.md ran"
