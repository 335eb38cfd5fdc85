#!/usr/bin/env bash
# Key files are secrets (docs/SECURITY.md, "Keys"): every binary that loads one (lvi_keygen
# --check, lvi_plant, lvi_controller, lvi_logger) refuses a FIFO, a symbolic link, a file of
# another user, a group- or world-readable file, and a file in a directory that group or others
# may write (without the sticky bit), each with exactly one line on stderr and exit status 2,
# within 5 s (a FIFO must not block the open). A good key in a private or a sticky /tmp-style
# directory is accepted. Usage: key_files_test.sh BUILD_DIR. Needs root (the other-owner case
# chowns a file); memq:// only.
set -uo pipefail
build="$1"
plant="$build/plant/lvi_plant"; ctl="$build/controller/main/lvi_controller"
logger="$build/tools/logger/lvi_logger"; keygen="$build/tools/keygen/lvi_keygen"
for b in "$plant" "$ctl" "$logger" "$keygen"; do
  [ -x "$b" ] || { echo "key_files_test.sh: missing $b"; exit 1; }
done
if [ "$(id -u)" -ne 0 ]; then echo "key_files_test.sh: needs root (chown); skipped"; exit 77; fi
export LCM_DEFAULT_URL=memq://
tmp="$(mktemp -d)"; trap 'rm -rf "$tmp"' EXIT
chmod 700 "$tmp"
"$keygen" "$tmp/good.key" 2>/dev/null || { echo "key_files_test.sh: lvi_keygen failed"; exit 1; }
mkfifo -m 600 "$tmp/fifo.key"
ln -s "$tmp/good.key" "$tmp/link.key"
cp "$tmp/good.key" "$tmp/other.key"; chown nobody "$tmp/other.key"
cp "$tmp/good.key" "$tmp/group.key"; chmod 640 "$tmp/group.key"
cp "$tmp/good.key" "$tmp/world.key"; chmod 604 "$tmp/world.key"
mkdir "$tmp/open" "$tmp/gw" "$tmp/sticky"
chmod 777 "$tmp/open"; chmod 770 "$tmp/gw"; chmod 1777 "$tmp/sticky"
for d in open gw sticky; do cp -p "$tmp/good.key" "$tmp/$d/k.key"; done

pass=0; fail=0
run() {  # run CMD...: rc_last, stderr in $tmp/err; 5 s at most
  rc_last=0
  timeout 5 "$@" >"$tmp/out" 2>"$tmp/err" </dev/null || rc_last=$?
}
refused() {  # refused LABEL PATTERN CMD...: exit 2, one stderr line matching PATTERN
  local label="$1" pattern="$2"; shift 2
  run "$@"
  local lines; lines="$(wc -l <"$tmp/err")"
  if [ "$rc_last" -eq 2 ] && [ "$lines" -eq 1 ] && grep -q -- "$pattern" "$tmp/err"; then
    pass=$((pass + 1)); echo "ok   $label: $(cat "$tmp/err")"
  else
    fail=$((fail + 1)); echo "FAIL $label: exit $rc_last (124 = hung), $lines stderr lines:"
    head -3 "$tmp/err" | sed 's/^/     /'
  fi
}
cases=("fifo.key|not a regular file" "link.key|symbolic link" "other.key|belongs to uid"
       "group.key|mode 0640" "world.key|mode 0604" "open/k.key|writable by group or others"
       "gw/k.key|writable by group or others")
for c in "${cases[@]}"; do
  f="${c%%|*}"; pat="${c#*|}"
  refused "lvi_keygen --check $f" "$pat" "$keygen" --check "$tmp/$f"
  refused "lvi_plant --key-file $f" "$pat" "$plant" --key-file "$tmp/$f"
  refused "lvi_controller --key-file $f" "$pat" "$ctl" --key-file "$tmp/$f"
  refused "lvi_logger --key-file $f" "$pat" "$logger" --key-file "$tmp/$f" --out "$tmp/logout"
done
# Accepted: a good key in the private folder and in a sticky world-writable one.
for f in good.key sticky/k.key; do
  run "$keygen" --check "$tmp/$f"
  if [ "$rc_last" -eq 0 ] && [ ! -s "$tmp/err" ]; then
    pass=$((pass + 1)); echo "ok   lvi_keygen --check $f accepted"
  else
    fail=$((fail + 1)); echo "FAIL lvi_keygen --check $f: exit $rc_last: $(head -1 "$tmp/err")"
  fi
done
echo "key_files_test.sh: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
