#!/usr/bin/env bash
# Malformed scenario, config and URDF files (and bad flags) for every binary: each case must end
# with exactly one line on stderr and exit status 2, never a crash, a hang or a traceback.
# Usage: bad_files_test.sh BUILD_DIR. Runs with memq:// only (no network).
set -uo pipefail
build="$1"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
plant="$build/plant/lvi_plant"; ctl="$build/controller/main/lvi_controller"
logger="$build/tools/logger/lvi_logger"; fault="$build/tools/fault/lvi_fault"
keygen="$build/tools/keygen/lvi_keygen"
model_bin="$build/tools/lvi_model/lvi_model"; sim="$build/tools/lvi_sim/lvi_sim"
for b in "$plant" "$ctl" "$logger" "$fault" "$keygen" "$model_bin" "$sim"; do
  [ -x "$b" ] || { echo "bad_files_test.sh: missing $b; skipped"; exit 77; }
done
export LCM_DEFAULT_URL=memq://
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
paper="$root/scenarios/paper.toml"

# Files.
printf 'name = "x"\nduration = [1, 2\n' >"$tmp/syntax.toml"
sed 's/^duration = 10.0.*/duration = "ten"/' "$paper" >"$tmp/wrong_type.toml"
sed 's/^duration = 10.0.*/duration = -1.0/' "$paper" >"$tmp/negative.toml"
{ cat "$paper"; printf '\n[gains]\ntask_kq = 1.0\n'; } >"$tmp/dup_table.toml"
sed 's/^frame = .*/frame = "no_such_link"/' "$paper" >"$tmp/frame.toml"
{ printf 'speed = 2.0\n'; cat "$paper"; } >"$tmp/unknown_key.toml"
sed 's/^q0 = .*/q0 = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6]/' "$paper" >"$tmp/q0_size.toml"
sed 's/^q0 = .*/q0 = [0.0, nan, 0.2, 0.3, 0.4, 0.5]/' "$paper" >"$tmp/q0_nan.toml"
sed 's/^scheme = .*/scheme = "fastest"/' "$paper" >"$tmp/scheme.toml"
printf '<robot name="r"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>' >"$tmp/truncated.urdf"
printf 'not xml at all\n' >"$tmp/garbage.urdf"
sed "s|^urdf = .*|urdf = \"$tmp/garbage.urdf\"|" "$paper" >"$tmp/bad_urdf.toml"
printf '\x00\xff\xfe binary \x01\n' >"$tmp/binary.toml"
printf '[plant]\ndt = -0.001\n' >"$tmp/plant_dt.toml"
printf '[plant]\nsubstepz = 2\n' >"$tmp/plant_key.toml"
printf '[watchdog]\ntimeout = "soon"\n' >"$tmp/plant_type.toml"
printf '[start]\nq = [0.0, 0.1]\n' >"$tmp/plant_q.toml"
printf '[plant\ndt = 0.001\n' >"$tmp/plant_syntax.toml"
: >"$tmp/empty.urdf"
# What a URDF may not hold (docs/MODEL.md): a <mimic> joint, a second moving chain (a moving
# side branch), a floating joint; each refused with a line that says why.
ur5="$root/models/ur5/ur5.urdf"
sed 's#<joint name="elbow_joint" type="revolute">#&<mimic joint="shoulder_lift_joint"/>#' "$ur5" >"$tmp/mimic.urdf"
sed 's#<joint name="base_link-base_fixed_joint" type="fixed">#<joint name="base_link-base_fixed_joint" type="revolute"><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>#' \
  "$ur5" >"$tmp/branch.urdf"
sed 's#<joint name="wrist_3_link-tool0_fixed_joint" type="fixed">#<joint name="wrist_3_link-tool0_fixed_joint" type="floating">#' \
  "$ur5" >"$tmp/floating.urdf"
sed 's#<joint name="shoulder_pan_joint" type="revolute">#<joint name="shoulder_pan_joint" type="planar">#' \
  "$ur5" >"$tmp/planar.urdf"
ur5_line="$root/scenarios/ur5_line.toml"
for f in mimic branch floating planar; do
  sed "s|^urdf = .*|urdf = \"$tmp/$f.urdf\"|" "$ur5_line" >"$tmp/urdf_$f.toml"
done

# Key files (docs/SECURITY.md): 32 bytes, no group/other permission bits.
"$keygen" "$tmp/good.key" 2>/dev/null
cp "$tmp/good.key" "$tmp/world.key"; chmod 644 "$tmp/world.key"
cp "$tmp/good.key" "$tmp/group.key"; chmod 640 "$tmp/group.key"
(umask 077; head -c 31 /dev/urandom >"$tmp/short.key"; head -c 33 /dev/urandom >"$tmp/long.key"
 head -c 32 /dev/zero >"$tmp/zero.key"; : >"$tmp/empty.key")
mkdir -p "$tmp/dir.key"; chmod 700 "$tmp/dir.key"

pass=0; fail=0
expect2p() {  # expect2p LABEL PATTERN CMD...: as expect2, and the line matches PATTERN
  local label="$1" pattern="$2"; shift 2
  expect2 "$label" "$@"
  if [ "$rc_last" -eq 2 ] && ! grep -q -- "$pattern" "$tmp/err"; then
    pass=$((pass - 1)); fail=$((fail + 1)); echo "FAIL $label: stderr does not match '$pattern'"
  fi
}
expect2() {  # expect2 LABEL CMD...: exit 2, exactly one non-empty line on stderr
  local label="$1"; shift
  local rc=0
  timeout 20 "$@" >"$tmp/out" 2>"$tmp/err" </dev/null || rc=$?
  rc_last=$rc
  local lines; lines="$(wc -l <"$tmp/err")"
  if [ "$rc" -eq 2 ] && [ "$lines" -eq 1 ] && [ -s "$tmp/err" ]; then
    pass=$((pass + 1)); echo "ok   $label: $(cat "$tmp/err")"
  else
    fail=$((fail + 1)); echo "FAIL $label: exit $rc, $lines stderr lines:"; head -5 "$tmp/err" | sed 's/^/     /'
  fi
}
for f in syntax wrong_type negative dup_table unknown_key frame q0_size q0_nan scheme bad_urdf binary; do
  expect2 "lvi_controller --scenario $f.toml" "$ctl" --scenario "$tmp/$f.toml" --lcm-url memq:// --insecure
done
expect2 "lvi_controller --scenario missing" "$ctl" --scenario "$tmp/none.toml" --lcm-url memq:// --insecure
# --resume checks the whole scenario before it waits for a state (no plant here: a wait would
# end with exit 3 after the startup timeout, not 2).
for f in syntax frame q0_size q0_nan scheme bad_urdf; do
  expect2 "lvi_controller --resume --scenario $f.toml" "$ctl" --resume --scenario "$tmp/$f.toml" --lcm-url memq:// --insecure
done
expect2 "lvi_controller --rate -5" "$ctl" --rate -5 --lcm-url memq:// --insecure
expect2 "lvi_controller --mode fast" "$ctl" --mode fast --lcm-url memq:// --insecure
for f in plant_dt plant_key plant_type plant_q plant_syntax binary; do
  expect2 "lvi_plant --config $f.toml" "$plant" --config "$tmp/$f.toml" --lcm-url memq:// --insecure
done
expect2 "lvi_plant --config missing" "$plant" --config "$tmp/none.toml" --lcm-url memq:// --insecure
for f in truncated garbage empty; do
  expect2 "lvi_plant --urdf $f.urdf" "$plant" --urdf "$tmp/$f.urdf" --lcm-url memq:// --insecure
  expect2 "lvi_logger --urdf $f.urdf" "$logger" --urdf "$tmp/$f.urdf" --lcm-url memq:// --out "$tmp/logout" --insecure
done
for f in mimic:"mimic" branch:"second moving chain" floating:"unsupported joint type" planar:"unsupported joint type"; do
  u="${f%%:*}"; why="${f#*:}"
  expect2p "lvi_plant --urdf $u.urdf" "$why" "$plant" --urdf "$tmp/$u.urdf" --lcm-url memq:// --insecure
  expect2p "lvi_logger --urdf $u.urdf" "$why" "$logger" --urdf "$tmp/$u.urdf" --lcm-url memq:// --out "$tmp/logout" --insecure
  expect2p "lvi_controller --scenario urdf_$u.toml" "$why" "$ctl" --scenario "$tmp/urdf_$u.toml" --lcm-url memq:// --insecure
  expect2p "lvi_model --urdf $u.urdf" "$why" "$model_bin" --urdf "$tmp/$u.urdf"
  expect2p "lvi_sim --scenario urdf_$u.toml" "$why" "$sim" --scenario "$tmp/urdf_$u.toml" --quiet
done
expect2 "lvi_plant --q0 1,2" "$plant" --q0 1,2 --lcm-url memq:// --insecure
expect2 "lvi_plant --watchdog-timeout -1" "$plant" --watchdog-timeout -1 --lcm-url memq:// --insecure
expect2 "lvi_logger --rate x" "$logger" --rate x --lcm-url memq:// --insecure
expect2 "lvi_fault resume-scenario syntax" "$fault" resume-scenario --scenario "$tmp/syntax.toml" --q 0,0,0,0,0,0 --out "$tmp/r.toml"
expect2 "lvi_fault resume-scenario --q 5 joints" "$fault" resume-scenario --scenario "$paper" --q 0,0,0,0,0 --out "$tmp/r.toml"
expect2 "lvi_fault resume-scenario --q nan" "$fault" resume-scenario --scenario "$paper" --q 0,nan,0,0,0,0 --out "$tmp/r.toml"
expect2 "lvi_fault resume-scenario --q past a limit" "$fault" resume-scenario --scenario "$paper" --q 0,10,0,0,0,0 --out "$tmp/r.toml"
expect2 "lvi_fault analyze missing log" "$fault" analyze --log "$tmp/none.lcmlog"

# Keys: every binary that talks LCM refuses to run without a usable key (or --insecure).
for b in plant ctl logger; do
  bin="${!b}"
  extra=(); [ "$b" = logger ] && extra=(--out "$tmp/logout")
  expect2p "$b without --key-file or --insecure" "no key" "$bin" "${extra[@]}"
  expect2p "$b --key-file missing" "No such file" "$bin" --key-file "$tmp/none.key" "${extra[@]}"
  expect2p "$b --key-file mode 0644" "mode 0644" "$bin" --key-file "$tmp/world.key" "${extra[@]}"
  expect2p "$b --key-file mode 0640" "mode 0640" "$bin" --key-file "$tmp/group.key" "${extra[@]}"
  expect2p "$b --key-file 31 bytes" "31 bytes" "$bin" --key-file "$tmp/short.key" "${extra[@]}"
  expect2p "$b --key-file 33 bytes" "33 bytes" "$bin" --key-file "$tmp/long.key" "${extra[@]}"
  expect2p "$b --key-file empty" "0 bytes" "$bin" --key-file "$tmp/empty.key" "${extra[@]}"
  expect2p "$b --key-file all zero" "all zero" "$bin" --key-file "$tmp/zero.key" "${extra[@]}"
  expect2p "$b --key-file a directory" "not a regular file" "$bin" --key-file "$tmp/dir.key" "${extra[@]}"
  expect2p "$b --key-file and --insecure" "exclude each other" "$bin" --key-file "$tmp/good.key" --insecure "${extra[@]}"
done
expect2p "lvi_keygen onto an existing file" "File exists" "$keygen" "$tmp/good.key"
expect2p "lvi_keygen into a missing folder" "No such file" "$keygen" "$tmp/none/x.key"
expect2p "lvi_keygen --check mode 0644" "mode 0644" "$keygen" --check "$tmp/world.key"
expect2 "lvi_keygen without a file" "$keygen"
expect2p "lvi_fault --key-file mode 0644" "mode 0644" "$fault" snapshot --key-file "$tmp/world.key"
if [ "$(stat -c '%a %s' "$tmp/good.key")" = "600 32" ]; then
  pass=$((pass + 1)); echo "ok   lvi_keygen writes 32 bytes with mode 0600"
else
  fail=$((fail + 1)); echo "FAIL lvi_keygen: $(stat -c '%a %s' "$tmp/good.key")"
fi
echo "bad_files_test.sh: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
