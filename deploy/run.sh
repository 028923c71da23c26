#!/usr/bin/env bash
# Flies one scenario: installs what is missing and builds if needed, then hands over (exec) to the
# launcher, tools/launch, which validates the scenario, starts, restarts and stops the services,
# keeps their logs, handles Ctrl-C, draws the figures and the report, prints the metrics and
# sets the exit status (docs/ARCHITECTURE.md, "The launcher"). Every option is the launcher's:
# `run.sh --help` prints them.
#
# Two layouts: in the source tree (ROOT/deploy/run.sh) it builds ROOT/build if needed and the
# launcher is ROOT/tools/launch; installed (PREFIX/bin/uav_run) it builds nothing and the
# launcher is PREFIX/share/uav-follow/tools/launch. --bin DIR (or UAV_BIN) names the binary
# directory; a build tree named so is built like ROOT/build.
set -euo pipefail

here=$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")
if [ -f "$here/install-deps.sh" ] && [ -d "$here/scenarios" ]; then
  layout=source root=$(cd "$here/.." && pwd) prog=deploy/run.sh
  launch="$root/tools/launch" build=1
else
  layout=installed root="" prog=$(basename "${BASH_SOURCE[0]}")
  launch="$here/../share/uav-follow/tools/launch" build=0
fi
if ! command -v python3 >/dev/null; then
  [ "$layout" = source ] && "$root/deploy/install-deps.sh"
  command -v python3 >/dev/null || { echo "run.sh: python3 is not installed (the launcher," \
    "tools/launch, needs it; deploy/install-deps.sh installs it)" >&2; exit 1; }
fi
if [ ! -f "$launch" ]; then
  echo "run.sh: no launcher $launch (is uav-follow installed there?)" >&2
  exit 2
fi

# What the build needs of the options: --bin and --no-build. The launcher checks them all, before
# anything is built (a bad option exits 2 at once); --help is its.
"$launch" --prog "$prog" --check-args "$@" || exit $?
bin="${UAV_BIN:-}"
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  case "${args[$i]}" in
    -h|--help) exec "$launch" --prog "$prog" --help ;;
    --bin) bin="${args[$((i + 1))]}"; i=$((i + 1)) ;;
    --out|--swap|--domain|--hosts|--loss|--duration|--set) i=$((i + 1)) ;;
    --no-build) build=0 ;;
  esac
done
# A build tree named by --bin is built like the source tree's own build/ (an install is not).
build_dir="$root/build"
if [ -n "$bin" ]; then
  [ -d "$bin" ] || { echo "run.sh: --bin $bin is not a directory" >&2; exit 2; }
  build_dir=$(dirname "$(cd "$bin" && pwd -P)")
  [ -f "$build_dir/CMakeCache.txt" ] || build=0
fi

if [ "$build" -eq 1 ]; then
  "$root/deploy/install-deps.sh"
  if [ ! -f "$build_dir/CMakeCache.txt" ]; then
    cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  if ! cmake --build "$build_dir" -- -j"$(nproc)" >"$build_dir/last-build.log" 2>&1; then
    tail -n 30 "$build_dir/last-build.log" >&2
    echo "run.sh: the build failed (full log: $build_dir/last-build.log)" >&2
    exit 1
  fi
fi
exec "$launch" --prog "$prog" "$@"
