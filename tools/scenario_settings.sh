#!/usr/bin/env bash
# A scenario's run settings for the shell scripts, read by the binaries' own parser
# (`lvi_sim --print-scenario`, the controller's scenario reader), never by a reader of the
# scripts': a valid TOML scenario reads the same in every script as in the controller.
#
#   lvi_scenario_load SIM_BIN SCENARIO [ARGS...]   reads the settings (ARGS: e.g. --scheme mvn);
#                                                  on a bad scenario prints lvi_sim's one-line error
#                                                  and returns 2
#   lvi_scenario_get KEY                           prints one setting: name, source, urdf (absolute),
#                                                  frame, task_type, scheme, duration, hold, rate_hz,
#                                                  q0 (comma-separated rad; empty when unset)
# Sourced by tools/launch.sh, tools/fault/fault_run.sh and tools/fault/twohost.sh.

lvi_scenario_settings_=""

lvi_scenario_load() {
  local sim="$1" scenario="$2"
  shift 2
  if [ ! -x "$sim" ]; then
    echo "missing binary '$sim' (it reads the scenario; build it first)" >&2
    return 2
  fi
  local out
  if ! out="$("$sim" --scenario "$scenario" --print-scenario "$@" 2>&1)"; then
    printf '%s\n' "${out##*$'\n'}" >&2
    return 2
  fi
  lvi_scenario_settings_="$out"
}

lvi_scenario_get() {
  printf '%s\n' "$lvi_scenario_settings_" | sed -n "s/^$1=//p" | head -n 1
}
