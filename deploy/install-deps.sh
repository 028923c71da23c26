#!/usr/bin/env bash
# Installs the Debian packages uav-follow needs, in two sets: the run set (what building the
# programs and flying need; deploy/run.sh installs it) and, with --tests, the test set too (what
# only the tests need; deploy/test.sh installs both). Idempotent: packages already present are
# skipped, and nothing is fetched when all of them are installed (one dpkg-query call).
set -euo pipefail

usage() {
  cat <<'EOF'
usage: deploy/install-deps.sh [--tests] [--list]

Installs (apt-get, through sudo unless root) the Debian packages uav-follow needs that are not
installed yet; does nothing, quickly, when every one is there.
  (no option)  the run set: building the programs (compiler, CMake, Ninja, ccache, Fast DDS and
               fastddsgen, Eigen, Simbody, OMPL, OctoMap, yaml-cpp, nlohmann_json, zstd,
               websocketpp) and flying (Python with NumPy and Matplotlib for the figures and the
               report, PyYAML for tools/sweep, openssl for --secure, fastdds-tools, iproute2,
               iptables and procps for --hosts); what deploy/run.sh installs
  --tests      the run set and the test set: GoogleTest, clang and its fuzzer runtime, chromium,
               Node.js and npm, stress-ng, Slurm and munge, Cyclone DDS and libyaml; what
               deploy/test.sh installs
  --list       print the packages of the set, one a line, and install nothing
  -h, --help   this help
Exit status: 0 when every package is installed (or listed), 2 for a bad option, else apt-get's.
EOF
}

# Building and flying.
run_packages=(
  build-essential cmake ninja-build ccache pkg-config libzstd-dev
  # the DDS library, and fastddsgen (Java) that generates the IDL's C++ types at build time
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless
  libeigen3-dev libsimbody-dev
  # OMPL's CMake configuration links these Boost libraries
  libompl-dev libboost-filesystem-dev libboost-serialization-dev libboost-system-dev
  liboctomap-dev libyaml-cpp-dev nlohmann-json3-dev
  # the viewer's HTTP and WebSocket server (standalone Asio)
  libwebsocketpp-dev libasio-dev
  # the launcher, tools/plot, tools/report; tools/sweep reads its YAML with PyYAML
  python3 python3-numpy python3-matplotlib python3-yaml
  # run.sh --secure: the DDS Security keys (deploy/security/make-keys.sh); the launcher's setpriv
  # and chrt
  openssl util-linux
  # run.sh --hosts: Fast DDS's discovery server (fastdds), the namespaces, links and loss rules
  fastdds-tools iproute2 iptables procps
)

# What only the tests need.
test_packages=(
  libgtest-dev
  # the fuzz targets (deploy/test.sh's clang build with libFuzzer and the sanitizers)
  clang libclang-rt-14-dev
  # the viewer's and the report's pages in a headless browser
  chromium
  # the Foxglove and MCAP tests run JavaScript clients
  nodejs
  # integration_loaded's load, integration_sweep's one-node Slurm cluster
  stress-ng slurm-wlm munge
  # integration_interop: Cyclone DDS playing roles (interop/cyclone, its YAML reader libyaml)
  cyclonedds-dev cyclonedds-tools libyaml-dev
)
# npm (the Foxglove and MCAP tests install their JavaScript packages with it): Debian's package,
# unless an npm is already there, as a Node.js build that bundles npm conflicts with Debian's
# package.
if ! command -v npm >/dev/null 2>&1; then
  test_packages+=(npm)
fi

tests=0 list=0
for a in "$@"; do
  case "$a" in
    --tests) tests=1 ;;
    --list) list=1 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "install-deps.sh: unknown option '$a' (see --help)" >&2; exit 2 ;;
  esac
done

packages=("${run_packages[@]}")
if [ "$tests" -eq 1 ]; then
  packages+=("${test_packages[@]}")
fi
if [ "$list" -eq 1 ]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi

# The packages dpkg has installed, of those asked (one call: quick when all are there).
installed=$(dpkg-query -W -f='${Package} ${db:Status-Abbrev}\n' "${packages[@]}" 2>/dev/null |
  awk '$2 == "ii" {print $1}') || true
missing=()
for p in "${packages[@]}"; do
  if ! grep -qxF "$p" <<<"$installed"; then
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
