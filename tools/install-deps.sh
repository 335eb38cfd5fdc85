#!/usr/bin/env bash
# Installs the Debian 12 packages lvictl needs and, for the tests, the Python virtual environment
# the package lvictl is built and tested with (python/, docs/PYTHON.md): $LVI_VENV (default
# /opt/lvictl/venv), made from Debian's /usr/bin/python3 (3.11, the Python of Debian 12 and so of
# CI; not a pyenv one on PATH) with --system-site-packages (Debian's numpy and matplotlib) plus
# the pinned PyPI packages below. Idempotent: what is present is left alone. Works as root or
# through sudo.
#
# Usage: tools/install-deps.sh [--runtime]
#   (no option)  everything: the build, the tests, benchmarks, fuzzers, lcm-spy, figures, the
#                Python venv (tools/test.sh)
#   --runtime    only what the binaries need to build and run (tools/demo.sh); no venv
set -euo pipefail

# PyPI packages of the venv, pinned: the module's build (nanobind, scikit-build-core), its tests
# (pytest), lvictl's event-log reader (lcm's EventLog) and the viewer's browser tests (selenium,
# driving Debian's chromium; 4.27.1: later releases need a newer certifi than PyPI's mirror here has).
VENV_PACKAGES=(nanobind==2.15.0 scikit-build-core==1.2.1 pytest==9.2.0 lcm==1.5.3 selenium==4.27.1)

runtime_only=0
for a in "$@"; do
  case "$a" in
    --runtime) runtime_only=1 ;;
    -h|--help) sed -n '2,14p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "install-deps: unknown option '$a' (see --help)" >&2; exit 2 ;;
  esac
done

# What the binaries need to build and run (tools/demo.sh): the toolchain, the libraries they
# link, and the tools launch.sh uses.
RUNTIME_PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # libraries the code links against
  libeigen3-dev libbullet-dev libbullet-extras-dev liburdfdom-dev libtinyxml2-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  # message authentication (libsodium)
  libsodium-dev
  # well-kept helpers: CLI parsing, JSON, TOML (see docs/DESIGN.md, "Dependencies")
  libcli11-dev nlohmann-json3-dev libtomlplusplus-dev
  # namespaces for multicast runs (launch.sh --netns), process tools
  iproute2 procps psmisc
  # the viewer's page (tools/view.sh, docs/VIEWER.md): three.js, inlined into every page
  libjs-three
)
# Everything else the tests, benchmarks, fuzzers, lcm-spy and the figures need (tools/test.sh).
TEST_PACKAGES=(
  # OpenSSL's libcrypto only for the cost comparison bench
  libssl-dev
  # tests and benchmarks
  libgtest-dev googletest libbenchmark-dev
  rt-tests  # cyclictest: the machine's floor beside the loop (bench/loop/loop_vs_cyclictest.sh)
  # lcm-spy and the Java types jar
  default-jdk-headless liblcm-java libjchart2d-java
  xvfb xauth  # headless lcm-spy check (tests/tools/spy_test.sh)
  chromium chromium-driver  # the viewer's browser tests (tests/view, headless, software WebGL)
  # figures
  python3 python3-matplotlib python3-numpy
  # the Python package (python/): headers and venv for Debian's python3 (the rest from PyPI, above)
  python3-dev python3-venv python3-pip
  # fuzzing
  clang libclang-rt-14-dev
)

PACKAGES=("${RUNTIME_PACKAGES[@]}")
[ "$runtime_only" -eq 1 ] || PACKAGES+=("${TEST_PACKAGES[@]}")

if [ "$(id -u)" -eq 0 ]; then SUDO=(); else SUDO=(sudo); fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
else
  echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${SUDO[@]}" apt-get update -qq
  "${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
  echo "install-deps: done"
fi
[ "$runtime_only" -eq 0 ] || exit 0

venv="${LVI_VENV:-/opt/lvictl/venv}"
stamp="$venv/.lvictl-packages"
if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "${VENV_PACKAGES[*]}" ]; then
  echo "install-deps: venv $venv up to date"
  exit 0
fi
echo "install-deps: venv $venv: ${VENV_PACKAGES[*]}"
"${SUDO[@]}" mkdir -p "$(dirname "$venv")"
"${SUDO[@]}" /usr/bin/python3 -m venv --system-site-packages "$venv"
"${SUDO[@]}" "$venv/bin/python" -m pip install -q --disable-pip-version-check "${VENV_PACKAGES[@]}"
echo "${VENV_PACKAGES[*]}" | "${SUDO[@]}" tee "$stamp" >/dev/null
echo "install-deps: venv done"
