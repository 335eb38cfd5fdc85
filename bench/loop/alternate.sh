#!/usr/bin/env bash
# Old against new in the same minutes: bench/loop/loop_vs_cyclictest.sh for each variant in turn,
# both arms (the PUMA560's paper task, the Panda's line), 1 and 4 kHz, ROUNDS rounds; round 1 runs
# the variants in the order given, round 2 in the reverse order, and so on (so neither side always
# runs first). One JSON line per run (loop_vs_cyclictest.sh's object with "variant", "arm",
# "round" added) appended to OUT, then a table of every run (bench/loop/alternate_table.py).
#
# Usage: bench/loop/alternate.sh [--rounds N] [--rates "1000 250"] [--arms "puma panda"] --out FILE
#          LABEL=BUILD[:OPTION[:OPTION...]] ...
#   LABEL=BUILD:OPTS   a variant: its label, its build directory, and loop_vs_cyclictest.sh options
#                      separated by ':' (e.g. warm=build:--warm, old=/path/to/main/build)
#   --rounds N         rounds (default 2)
#   --rates LIST       periods in us (default "1000 250")
#   --arms LIST        puma (scenarios/paper.toml) and/or panda (scenarios/panda_line.toml)
#   --out FILE         the JSON lines (appended)
# Each run takes about the task's 10.5 s twice (cyclictest, then the loop) plus start-up: ~24 s.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
die() { echo "alternate.sh: $*" >&2; exit 2; }
rounds=2
rates="1000 250"
arms="puma panda"
out=""
variants=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) sed -n '2,17p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    --rounds) [ $# -ge 2 ] || die "--rounds needs a value"; rounds="$2"; shift 2 ;;
    --rates) [ $# -ge 2 ] || die "--rates needs a value"; rates="$2"; shift 2 ;;
    --arms) [ $# -ge 2 ] || die "--arms needs a value"; arms="$2"; shift 2 ;;
    --out) [ $# -ge 2 ] || die "--out needs a value"; out="$2"; shift 2 ;;
    *=*) variants+=("$1"); shift ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[ -n "$out" ] || die "--out is required"
[ "${#variants[@]}" -ge 1 ] || die "give at least one LABEL=BUILD variant"
[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || die "--rounds: expected a whole number >= 1, got '$rounds'"
for v in "${variants[@]}"; do
  b="${v#*=}"; b="${b%%:*}"
  [ -x "$b/controller/main/lvi_controller" ] || die "variant '$v': no lvi_controller in '$b'"
done
for ((r = 1; r <= rounds; r++)); do
  order=("${variants[@]}")
  if [ $((r % 2)) -eq 0 ]; then
    order=(); for ((i = ${#variants[@]} - 1; i >= 0; i--)); do order+=("${variants[$i]}"); done
  fi
  for arm in $arms; do
    case "$arm" in
      puma) sc="$root/scenarios/paper.toml" ;;
      panda) sc="$root/scenarios/panda_line.toml" ;;
      *) die "--arms: expected puma or panda, got '$arm'" ;;
    esac
    for p in $rates; do
      for v in "${order[@]}"; do
        label="${v%%=*}"; rest="${v#*=}"; b="${rest%%:*}"; opts=()
        [ "$rest" != "$b" ] && IFS=: read -r -a opts <<< "${rest#*:}"
        echo "alternate.sh: round $r $arm ${p} us $label" >&2
        line="$("$here/loop_vs_cyclictest.sh" --period-us "$p" --scenario "$sc" --build "$b" "${opts[@]}" 2>/dev/null)" || true
        python3 -c 'import json,sys; d=json.loads(sys.argv[1]) if sys.argv[1] else {"error": "no output"}; d.update(variant=sys.argv[2], arm=sys.argv[3], round=int(sys.argv[4]), period_us=int(sys.argv[5])); print(json.dumps(d))' \
          "$line" "$label" "$arm" "$r" "$p" >> "$out"
      done
    done
  done
done
python3 "$here/alternate_table.py" "$out"
