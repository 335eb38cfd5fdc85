# Sourced by the fault tests that run processes in one network namespace of their own:
# creates the namespace and a temp folder, and on exit stops every process in `pids`, deletes
# the namespace and (unless KEEP is set) the folder. Needs root.
# After sourcing: $ns, $tmp, $url, pids=() (append background PIDs), lvi_test_root.
# shellcheck source=tools/netns.sh
source "$lvi_test_root/tools/netns.sh"
lvi_netns_require_root || exit 1
tmp="$(mktemp -d)"
ns="$(lvi_netns_unique_name)"
url="udpm://239.255.76.67:7667?ttl=0"
pids=()
lvi_test_cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  wait 2>/dev/null
  lvi_netns_delete "$ns"
  [ -n "${KEEP:-}" ] || rm -rf "$tmp"
}
trap lvi_test_cleanup EXIT
lvi_netns_create "$ns" || exit 1
