#!/usr/bin/env bash
# Installs every Debian 12 package that lvictl's build, tests and tools need, and the Python
# virtual environment the package lvictl is built and tested with (python/, docs/PYTHON.md):
# $LVI_VENV (default /opt/lvictl/venv), made from Debian's /usr/bin/python3 (3.11, the Python
# of Debian 12 and so of CI; not a pyenv one on PATH) with --system-site-packages (Debian's
# numpy and matplotlib) plus the pinned PyPI packages below.
# Idempotent: packages already present are left alone. Works as root or through sudo.
set -euo pipefail

# PyPI packages of the venv, pinned: the module's build (nanobind, scikit-build-core), its tests
# (pytest) and lvictl's event-log reader (lcm's EventLog).
VENV_PACKAGES=(nanobind==2.15.0 scikit-build-core==1.2.1 pytest==9.2.0 lcm==1.5.3)

PACKAGES=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # libraries the code links against
  libeigen3-dev libbullet-dev libbullet-extras-dev liburdfdom-dev libtinyxml2-dev
  liblcm-dev liblcm-bin libglib2.0-dev
  # message authentication (libsodium); OpenSSL's libcrypto only for the cost comparison bench
  libsodium-dev libssl-dev
  # well-kept helpers: CLI parsing, JSON, TOML (see docs/DESIGN.md, "Dependencies")
  libcli11-dev nlohmann-json3-dev libtomlplusplus-dev
  # tests and benchmarks
  libgtest-dev googletest libbenchmark-dev
  # lcm-spy and the Java types jar
  default-jdk-headless liblcm-java libjchart2d-java
  # namespaces for multicast tests, process tools
  iproute2 procps psmisc
  xvfb xauth  # headless lcm-spy check (tests/tools/spy_test.sh)
  # figures
  python3 python3-matplotlib python3-numpy
  # the Python package (python/): headers and venv for Debian's python3 (the rest from PyPI, below)
  python3-dev python3-venv python3-pip
  # fuzzing
  clang libclang-rt-14-dev
)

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
