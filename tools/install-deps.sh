#!/usr/bin/env bash
# Installs every Debian 12 package that lvictl's build, tests and tools need.
# Idempotent: packages already present are left alone. Works as root or through sudo.
set -euo pipefail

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
  exit 0
fi

echo "install-deps: installing ${#missing[@]} package(s): ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${SUDO[@]}" apt-get update -qq
"${SUDO[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install-deps: done"
