#!/usr/bin/env bash
# Java decodes what C++ encoded: lvi_encode_samples writes one signed message of each lvi type
# and the values it put in; DecodeSamples (compiled here against LCM's jar and the lcm-spy types
# jar) decodes the bytes with the lcm-gen Java classes and prints the same fields. Every line must
# match: integers, strings, the MAC bytes and every double bit for bit. No network, no root.
# Usage: java_decode_test.sh SOURCE_DIR LVI_ENCODE_SAMPLES TYPES_JAR
set -uo pipefail
src="$1"; enc="$2"; jar="$3"
lcmjar=/usr/share/java/lcm.jar
for f in "$enc" "$jar" "$lcmjar"; do [ -e "$f" ] || { echo "FAIL: missing $f"; exit 1; }; done
command -v javac >/dev/null || { echo "FAIL: javac missing (tools/install-deps.sh installs a JDK)"; exit 1; }
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
"$enc" "$tmp" >"$tmp/cpp.txt" || { echo "FAIL: lvi_encode_samples"; exit 1; }
javac -d "$tmp" -cp "$lcmjar:$jar" "$src/tests/lcm/DecodeSamples.java" || { echo "FAIL: javac"; exit 1; }
java -cp "$tmp:$lcmjar:$jar" DecodeSamples "$tmp" >"$tmp/java.txt" || { echo "FAIL: java decode"; exit 1; }
if diff -u "$tmp/cpp.txt" "$tmp/java.txt"; then
  echo "ok: $(wc -l <"$tmp/cpp.txt") fields of 3 message types decoded by Java as C++ encoded them"
else
  echo "FAIL: Java decoded other values than C++ encoded"; exit 1
fi
