#!/usr/bin/env bash
# Network namespaces for LCM multicast runs: isolated, no traffic outside the namespace.
#
#   tools/netns.sh create [NAME]        create and configure NAME (default: a unique name); prints it
#   tools/netns.sh delete NAME          delete NAME (no error if it does not exist)
#   tools/netns.sh exec NAME CMD...     run CMD inside NAME
#   tools/netns.sh run [--name NAME] -- CMD...
#                                       create a unique namespace, run CMD inside it, delete the
#                                       namespace afterwards (also on Ctrl-C or failure) and exit
#                                       with CMD's status
#   tools/netns.sh --help
#
# A namespace gets exactly: `ip netns add NAME`, `ip -n NAME link set lo up`,
# `ip -n NAME link set lo multicast on`, `ip -n NAME route add 224.0.0.0/4 dev lo`.
# Only loopback exists inside it, so udpm://239.255.76.67:7667?ttl=0 traffic stays there.
# Needs root (or CAP_SYS_ADMIN). Other scripts source this file for the lvi_netns_* functions.

lvi_netns_usage() {
  sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
}

lvi_netns_require_root() {
  if [ "$(id -u)" -ne 0 ]; then
    echo "netns: network namespaces need root (run with sudo, or without --netns)" >&2
    return 2
  fi
  if ! command -v ip >/dev/null 2>&1; then
    echo "netns: the 'ip' command (iproute2) is not installed" >&2
    return 2
  fi
}

# Prints a fresh name: lvi-<pid>-<random>.
lvi_netns_unique_name() {
  printf 'lvi-%d-%05d%05d\n' "$$" "$RANDOM" "$RANDOM"
}

# lvi_netns_create NAME: create and configure; on any failure the half-made namespace is removed.
lvi_netns_create() {
  local name="$1"
  lvi_netns_require_root || return 2
  if ! ip netns add "$name"; then
    echo "netns: cannot create namespace '$name'" >&2
    return 1
  fi
  if ! { ip -n "$name" link set lo up &&
         ip -n "$name" link set lo multicast on &&
         ip -n "$name" route add 224.0.0.0/4 dev lo; }; then
    echo "netns: cannot configure loopback multicast in '$name'" >&2
    ip netns delete "$name" 2>/dev/null
    return 1
  fi
}

# lvi_netns_delete NAME: kills what still runs inside, then deletes. Quiet if absent.
lvi_netns_delete() {
  local name="$1"
  [ -n "$name" ] || return 0
  if ip netns list 2>/dev/null | awk '{print $1}' | grep -qx -- "$name"; then
    local pids
    pids="$(ip netns pids "$name" 2>/dev/null || true)"
    if [ -n "$pids" ]; then
      # shellcheck disable=SC2086
      kill -TERM $pids 2>/dev/null || true
      sleep 0.3
      pids="$(ip netns pids "$name" 2>/dev/null || true)"
      # shellcheck disable=SC2086
      [ -z "$pids" ] || kill -KILL $pids 2>/dev/null || true
    fi
    ip netns delete "$name" 2>/dev/null || true
  fi
}

lvi_netns_main() {
  local cmd="${1:-}"
  case "$cmd" in
    -h|--help|help)
      lvi_netns_usage
      return 0 ;;
    create)
      local name="${2:-$(lvi_netns_unique_name)}"
      lvi_netns_create "$name" || return $?
      echo "$name" ;;
    delete)
      [ -n "${2:-}" ] || { echo "netns: delete needs a NAME" >&2; return 2; }
      lvi_netns_require_root || return 2
      lvi_netns_delete "$2" ;;
    exec)
      [ -n "${2:-}" ] && [ -n "${3:-}" ] || { echo "netns: exec needs NAME and a command" >&2; return 2; }
      lvi_netns_require_root || return 2
      local name="$2"
      shift 2
      exec ip netns exec "$name" "$@" ;;
    run)
      shift
      local name=""
      while [ $# -gt 0 ]; do
        case "$1" in
          --name) [ -n "${2:-}" ] || { echo "netns: --name needs a value" >&2; return 2; }
                  name="$2"; shift 2 ;;
          --) shift; break ;;
          *) echo "netns: run: unexpected '$1' (expected --name NAME or --)" >&2; return 2 ;;
        esac
      done
      [ $# -gt 0 ] || { echo "netns: run needs a command after --" >&2; return 2; }
      [ -n "$name" ] || name="$(lvi_netns_unique_name)"
      lvi_netns_create "$name" || return $?
      # shellcheck disable=SC2064
      trap "lvi_netns_delete '$name'" EXIT
      trap "exit 130" INT
      trap "exit 143" TERM
      local rc=0
      ip netns exec "$name" "$@" || rc=$?
      return "$rc" ;;
    "")
      echo "netns: expected a command: create, delete, exec, run (see --help)" >&2
      return 2 ;;
    *)
      echo "netns: unknown command '$cmd' (expected create, delete, exec, run; see --help)" >&2
      return 2 ;;
  esac
}

# Run as a program unless sourced.
if [ "${BASH_SOURCE[0]}" = "$0" ]; then
  set -uo pipefail
  lvi_netns_main "$@"
  exit $?
fi
