#!/usr/bin/env bash
# Installs every Debian package uav-follow needs to build, run and test. Idempotent: packages
# already present are skipped, and nothing is fetched when all of them are installed.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config libzstd-dev
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless
  libeigen3-dev libsimbody-dev
  libompl-dev libboost-filesystem-dev libboost-serialization-dev libboost-system-dev
  liboctomap-dev libyaml-cpp-dev libgtest-dev
  python3 python3-numpy python3-matplotlib python3-yaml
  libwebsocketpp-dev libasio-dev nlohmann-json3-dev chromium nodejs
  clang libclang-rt-14-dev openssl
  procps util-linux stress-ng slurm-wlm munge
  cyclonedds-dev cyclonedds-tools libyaml-dev
  # run.sh --hosts: Fast DDS's discovery server (fastdds), the namespaces, links and loss rules
  fastdds-tools iproute2 iptables
)

# npm (the Foxglove and MCAP tests install their JavaScript packages with it): Debian's package,
# unless an npm is already there, as a Node.js build that bundles npm conflicts with Debian's
# package.
if ! command -v npm >/dev/null 2>&1; then
  packages+=(npm)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -q
"${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
