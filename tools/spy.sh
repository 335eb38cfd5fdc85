#!/usr/bin/env bash
# Starts lcm-spy with lvictl's message types on the classpath, so every channel decodes.
#
# Usage: tools/spy.sh [options] [-- extra lcm-spy arguments]
#   --lcm-url URL   LCM URL (default: $LCM_DEFAULT_URL, else udpm://239.255.76.67:7667?ttl=0)
#   --jar PATH      types jar (default: BUILD/lcmtypes/lvi_lcmtypes.jar, target lvi_lcmtypes_java;
#                   from an install: PREFIX/share/lvictl/java/lvi_lcmtypes.jar)
#   --build DIR     build directory (default: $LVI_BUILD_DIR, else the build/ beside tools/;
#                   where there is none, the installed jar beside this script)
#   --netns NAME    run inside an existing network namespace (see tools/netns.sh)
#   -h, --help      this text
#
# Debian's /usr/bin/lcm-spy wrapper does not work with Java 17 (it passes -Xincgc and
# overrides CLASSPATH), so this calls Java directly:
#   java -Djava.net.preferIPv4Stack=true -cp lcm.jar:jchart2d.jar:TYPES.jar lcm.spy.Spy --lcm-url=URL
# It needs a display (X11); under a headless machine use xvfb-run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/.." && pwd)"

usage() { sed -n '2,16p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; }
die() { echo "spy.sh: $*" >&2; exit 2; }

lcm_url="${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}"
build="${LVI_BUILD_DIR:-}"
jar=""
ns=""
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --lcm-url) [ -n "${2:-}" ] || die "--lcm-url needs a value"; lcm_url="$2"; shift 2 ;;
    --jar) [ -n "${2:-}" ] || die "--jar needs a value"; jar="$2"; shift 2 ;;
    --build) [ -n "${2:-}" ] || die "--build needs a value"; build="$2"; shift 2 ;;
    --netns) [ -n "${2:-}" ] || die "--netns needs a value"; ns="$2"; shift 2 ;;
    --) shift; extra=("$@"); break ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
if [ -z "$jar" ]; then
  # A build tree (--build, $LVI_BUILD_DIR, build/ beside tools/), else an install
  # (<prefix>/share/lvictl/tools/spy.sh beside <prefix>/share/lvictl/java/).
  if [ -z "$build" ] && [ ! -f "$root/build/lcmtypes/lvi_lcmtypes.jar" ] && [ -f "$root/java/lvi_lcmtypes.jar" ]; then
    jar="$root/java/lvi_lcmtypes.jar"
  else
    jar="${build:-$root/build}/lcmtypes/lvi_lcmtypes.jar"
  fi
fi

[ -f "$jar" ] || die "types jar '$jar' not found (build it: cmake --build ${build:-build} --target lvi_lcmtypes_java)"
command -v java >/dev/null 2>&1 || die "java not found (tools/install-deps.sh installs default-jdk-headless)"
for j in /usr/share/java/lcm.jar /usr/share/java/jchart2d.jar; do
  [ -f "$j" ] || die "'$j' not found (tools/install-deps.sh installs liblcm-java and libjchart2d-java)"
done

cmd=(java -Djava.net.preferIPv4Stack=true
     -cp "/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:$jar"
     lcm.spy.Spy "--lcm-url=$lcm_url" "${extra[@]}")
if [ -n "$ns" ]; then
  [ "$(id -u)" -eq 0 ] || die "--netns needs root"
  exec ip netns exec "$ns" "${cmd[@]}"
fi
exec "${cmd[@]}"
