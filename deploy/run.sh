#!/usr/bin/env bash
# Flies one scenario: installs what is missing and builds if needed, then hands over (exec) to the
# launcher, tools/launch, which validates the scenario, starts, restarts and stops the services,
# keeps their logs, handles Ctrl-C, draws the figures and the report, prints the metrics and
# sets the exit status (docs/ARCHITECTURE.md, "The launcher"). Every option is the launcher's:
# `run.sh --help` prints them.
#
# Two layouts: in the source tree (ROOT/deploy/run.sh) it installs the run set of
# deploy/install-deps.sh (not the tests' packages), builds in ROOT/build (or $UAV_BUILD_DIR) the
# programs a run needs, not the tests (a tree it configures itself is configured with
# -DUAV_TESTS=OFF), showing a progress line, and the launcher is ROOT/tools/launch; installed
# (PREFIX/bin/uav_run) it builds nothing and the launcher is PREFIX/share/uav-follow/tools/launch.
# --bin DIR (or UAV_BIN) names the binary directory; a build tree named so is built like
# ROOT/build. The build's jobs: $CMAKE_BUILD_PARALLEL_LEVEL, else the number of cores.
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
# A build tree named by --bin is built like the source tree's own build/ (an install is not);
# without --bin, UAV_BUILD_DIR names the tree to build and fly (default ROOT/build).
build_dir="${UAV_BUILD_DIR:-$root/build}"
if [ -n "$bin" ]; then
  [ -d "$bin" ] || { echo "run.sh: --bin $bin is not a directory" >&2; exit 2; }
  build_dir=$(dirname "$(cd "$bin" && pwd -P)")
  [ -f "$build_dir/CMakeCache.txt" ] || build=0
elif [ -n "${UAV_BUILD_DIR:-}" ] && [ "$layout" = source ]; then
  mkdir -p "$build_dir"
  build_dir=$(cd "$build_dir" && pwd -P)
  export UAV_BIN="$build_dir/bin"
fi
jobs="${CMAKE_BUILD_PARALLEL_LEVEL:-$(nproc)}"
log="$build_dir/last-build.log"

# progress LABEL: copies ninja's output (stdin) to the log; shows its [N/M] as one line updated in
# place on a terminal ("run.sh: building LABEL: N/M steps", N/M ninja's), else as a plain line
# every 10 s; ends with the last count and the time taken (nothing when there was nothing to do).
progress() {
  local label=$1 line n="" m="" tty=0 start=$SECONDS next=$SECONDS
  # On a terminal the line is there from the start (erased if nothing was to be done).
  [ -t 1 ] && tty=1 && printf 'run.sh: building %s' "$label"
  while IFS= read -r line; do
    printf '%s\n' "$line" >>"$log"
    # (CMake's check of its globs runs at every build: not a step of ours.)
    [[ $line != *"Re-checking globbed directories"* ]] || continue
    [[ $line =~ ^\[([0-9]+)/([0-9]+)\]\  ]] || continue
    n=${BASH_REMATCH[1]} m=${BASH_REMATCH[2]}
    if [ "$tty" -eq 1 ]; then
      printf '\r\033[Krun.sh: building %s: %s/%s steps' "$label" "$n" "$m"
    elif [ "$SECONDS" -ge "$next" ] && [ "$n" != "$m" ]; then
      echo "run.sh: building $label: $n/$m steps"
      next=$((SECONDS + 10))
    fi
  done
  [ "$tty" -eq 1 ] && printf '\r\033[K'
  if [ -n "$n" ]; then
    echo "run.sh: building $label: $n/$m steps ($((SECONDS - start)) s)"
  fi
}

# build_failed [WHAT]: the log's tail, what failed and where the whole log is; exit 1.
build_failed() {
  tail -n 30 "$log" >&2
  echo "run.sh: ${1:-the build} failed (full log: $log)" >&2
  exit 1
}

# build LABEL TARGET...: builds the targets, ninja's output through progress.
build() {
  local label=$1 status
  shift
  set +e
  cmake --build "$build_dir" --target "$@" -- -j"$jobs" 2>&1 | progress "$label"
  status=${PIPESTATUS[0]}
  set -e
  [ "$status" -eq 0 ] || build_failed
}

if [ "$build" -eq 1 ]; then
  "$root/deploy/install-deps.sh"
  mkdir -p "$build_dir"
  : >"$log"
  if [ ! -f "$build_dir/CMakeCache.txt" ]; then
    echo "run.sh: configuring $build_dir (cmake: the programs, not the tests)"
    cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUAV_TESTS=OFF \
      >>"$log" 2>&1 || build_failed "the configuration (cmake)"
  fi
  # The programs a run needs: uav_scenario first, which names every role's executables (the
  # registry, `uav_scenario roles`' 6th column), then those, the composed process, the viewer,
  # uav_mcap_info and uav_metrics (the launcher runs it for a run whose recorder died).
  build uav_scenario uav_scenario
  roles=$("$build_dir/bin/uav_scenario" roles) ||
    { echo "run.sh: $build_dir/bin/uav_scenario roles failed" >&2; exit 1; }
  mapfile -t targets < <(cut -f6 <<<"$roles" | tr ' ' '\n' | grep -v '^-\?$')
  [ ${#targets[@]} -gt 0 ] || { echo "run.sh: uav_scenario roles names no executable" >&2; exit 1; }
  build "the programs" "${targets[@]}" uav_composed uav_viewer uav_mcap_info uav_metrics
fi
exec "$launch" --prog "$prog" "$@"
