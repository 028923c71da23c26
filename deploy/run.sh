#!/usr/bin/env bash
# Flies one scenario: installs what is missing, builds if needed, validates the scenario, starts
# every service it names as its own process (logs in the run directory), shows progress, stops
# everything at the end or on Ctrl-C (no process is left behind) and prints the metrics.
#
# Two layouts: in the source tree (ROOT/deploy/run.sh) it builds ROOT/build if needed and takes
# the binaries from ROOT/build/bin, the scenarios from ROOT/deploy/scenarios and the tools from
# ROOT/tools; installed (PREFIX/bin/uav_run) it builds nothing and takes the binaries from
# PREFIX/bin and the data from PREFIX/share/uav-follow. --bin DIR (or UAV_BIN) names the binary
# directory; the data is then DIR/../share/uav-follow when that exists.
set -euo pipefail

here=$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")
if [ -f "$here/install-deps.sh" ] && [ -d "$here/scenarios" ]; then
  layout=source root=$(cd "$here/.." && pwd) prog=deploy/run.sh
  default_bin="$root/build/bin"
else
  layout=installed root="" prog=$(basename "${BASH_SOURCE[0]}")
  default_bin="$here"
fi
default_scenario=scenario3_heuristics

usage() {
  cat <<USAGE
usage: $prog [SCENARIO] [--out DIR] [--swap ROLE=EXECUTABLE]... [--domain N] [--view]
       $(printf '%*s' ${#prog} '') [--composed] [--secure] [--bin DIR] [--no-build]

  SCENARIO   a scenario file, or a name under the scenarios directory (deploy/scenarios/ in the
             source tree, share/uav-follow/scenarios/ installed; default: $default_scenario)
  --out DIR  run directory (default: runs/<scenario>-<date>-<time>, under the source tree, or
             under the current directory when installed)
  --swap ROLE=EXECUTABLE
             play ROLE (dynamics, sensors, target, avoidance, controller, recorder) with another
             executable: a name in the binary directory or a path
  --domain N DDS domain id (default: \$UAV_DOMAIN, else 0)
  --view     also start the live view (uav_viewer) and print its address (loopback only)
  --composed run every service of ours in one process (uav_composed), one thread each; a
             swapped role still runs on its own (also: the scenario key run.composed: true)
  --secure   DDS Security: authentication, access control and encryption, with the keys of
             make-keys.sh (made in \$UAV_SECURITY_DIR, else build/security in a build tree, else
             \${XDG_DATA_HOME:-~/.local/share}/uav-follow/security, if missing)
  --bin DIR  the directory of the executables (default: \$UAV_BIN, else build/bin in the source
             tree, else the directory of this script); the data is DIR/../share/uav-follow
             when it exists
  --no-build skip the dependency check and the build (an installed run.sh never builds)
Exit status: 0 when every service succeeded, 2 for a bad scenario or option, 1 otherwise.
USAGE
}

scenario="" out="" domain="${UAV_DOMAIN:-0}" build=1 view=0 secure=0 bin="${UAV_BIN:-}" composed=0
[ "$layout" = source ] || build=0
declare -a swaps=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --out) out="${2:?--out needs a directory}"; shift 2 ;;
    --swap) swaps+=("${2:?--swap needs ROLE=EXECUTABLE}"); shift 2 ;;
    --domain) domain="${2:?--domain needs a number}"; shift 2 ;;
    --bin) bin="${2:?--bin needs a directory}"; shift 2 ;;
    --no-build) build=0; shift ;;
    --view) view=1; shift ;;
    --composed) composed=1; shift ;;
    --secure) secure=1; shift ;;
    -*) echo "run.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) [ -z "$scenario" ] || { echo "run.sh: one scenario only ($scenario, $1)" >&2; exit 2; }
       scenario="$1"; shift ;;
  esac
done
[ -n "$scenario" ] || scenario="$default_scenario"
case "$domain" in ''|*[!0-9]*) echo "run.sh: --domain $domain is not a number" >&2; exit 2 ;; esac
bin_given=0
if [ -n "$bin" ]; then
  if [ ! -d "$bin" ]; then echo "run.sh: --bin $bin is not a directory" >&2; exit 2; fi
  bin=$(cd "$bin" && pwd -P) bin_given=1
else
  bin="$default_bin"
fi
# A build tree named by --bin is built like the source tree's own build/ (an install is not).
build_dir="$root/build"
if [ "$bin_given" -eq 1 ]; then
  build_dir=$(dirname "$bin")
  [ -f "$build_dir/CMakeCache.txt" ] || build=0
fi

# The data: next to the binaries of --bin as in an install (DIR/../share/uav-follow, which a
# build tree has once built), else the source tree's own files, else the install's of this
# script.
if [ "$bin_given" -eq 1 ] && { [ -d "$bin/../share/uav-follow" ] || [ "$build" -eq 1 ]; }; then
  data="$bin/../share/uav-follow"
elif [ "$layout" = source ]; then
  data=""
elif [ -d "$here/../share/uav-follow" ]; then
  data="$here/../share/uav-follow"
else
  echo "run.sh: no data directory $bin/../share/uav-follow (is uav-follow installed there?)" >&2
  exit 2
fi
if [ -n "$data" ]; then
  [ ! -d "$data" ] || data=$(cd "$data" && pwd)
  scenarios="$data/scenarios" tools="$data/tools" make_keys="$data/security/make-keys.sh"
else
  scenarios="$root/deploy/scenarios" tools="$root/tools"
  make_keys="$root/deploy/security/make-keys.sh"
fi

resolve_scenario() {  # a name under the scenarios directory, or a file; an absolute path after
  if [ ! -f "$scenario" ]; then
    for candidate in "$scenarios/$scenario" "$scenarios/$scenario.yaml"; do
      if [ -f "$candidate" ]; then scenario="$candidate"; break; fi
    done
  fi
  if [ ! -f "$scenario" ]; then
    echo "run.sh: no scenario file '$scenario' (nor $scenarios/$scenario.yaml)" >&2
    exit 2
  fi
  scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
}
# Before the build, unless the scenarios are those the build lays out.
scenario_resolved=0
if [ -d "$scenarios" ]; then resolve_scenario; scenario_resolved=1; fi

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
if [ -n "$data" ] && [ "$scenario_resolved" -eq 0 ]; then
  if [ ! -d "$data" ]; then echo "run.sh: the build made no $data" >&2; exit 1; fi
  data=$(cd "$data" && pwd)
  scenarios="$data/scenarios" tools="$data/tools" make_keys="$data/security/make-keys.sh"
fi
[ "$scenario_resolved" -eq 1 ] || resolve_scenario
if [ ! -x "$bin/uav_scenario" ]; then
  echo "run.sh: no executable $bin/uav_scenario (build the project, or name the binaries with" \
       "--bin DIR)" >&2
  exit 2
fi

# The scenario is refused before any service starts.
if ! "$bin/uav_scenario" check "$scenario"; then exit 2; fi
name=$("$bin/uav_scenario" info "$scenario" | sed -n 's/^name=//p')
mode=$("$bin/uav_scenario" info "$scenario" | sed -n 's/^mode=//p')
[ "$("$bin/uav_scenario" info "$scenario" | sed -n 's/^composed=//p')" = 1 ] && composed=1

declare -A exe=() swapped=()
declare -a roles=()
while read -r role executable; do
  roles+=("$role"); exe[$role]="$executable"
done < <("$bin/uav_scenario" services "$scenario")
for swap in "${swaps[@]}"; do
  role="${swap%%=*}" executable="${swap#*=}"
  if [ -z "${exe[$role]+x}" ]; then
    echo "run.sh: --swap $swap: the scenario has no role '$role' (roles: ${roles[*]})" >&2
    exit 2
  fi
  exe[$role]="$executable" swapped[$role]=1
done
# Composed: the roles not swapped become one process, "composed", started last; the master of the
# run (whose end ends the run) is then that process when it hosts dynamics.
master=dynamics composed_roles=""
if [ "$composed" -eq 1 ]; then
  declare -a separate=()
  for role in "${roles[@]}"; do
    if [ -n "${swapped[$role]+x}" ]; then separate+=("$role")
    else composed_roles="${composed_roles:+$composed_roles,}$role"; fi
  done
  [ -n "${swapped[dynamics]+x}" ] || master=composed
  roles=("${separate[@]}" composed)
  exe[composed]=uav_composed
fi
for role in "${roles[@]}"; do
  e="${exe[$role]}"
  case "$e" in */*) ;; *) e="$bin/$e" ;; esac
  if [ ! -x "$e" ]; then
    echo "run.sh: the $role executable '${exe[$role]}' is not an executable file ($e)" >&2
    exit 2
  fi
  exe[$role]="$e"
done

if [ "$secure" -eq 1 ]; then
  if [ -n "${UAV_SECURITY_DIR:-}" ]; then
    keys="$UAV_SECURITY_DIR"
  elif [ -f "$bin/../CMakeCache.txt" ]; then
    keys=$(cd "$bin/.." && pwd)/security
  else
    keys="${XDG_DATA_HOME:-$HOME/.local/share}/uav-follow/security"
  fi
  if [ ! -f "$keys/governance.p7s" ]; then
    "$make_keys" "$keys" >/dev/null || {
      echo "run.sh: could not make the security keys in $keys" >&2; exit 1; }
  fi
  export UAV_SECURITY_DIR="$keys"
fi

if [ -z "$out" ]; then
  out="${root:-$PWD}/runs/$name-$(date +%Y%m%d-%H%M%S)"
fi
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
cp "$scenario" "$out/scenario.yaml"
rm -f "$out/progress" "$out/metrics.json"
rm -rf "$out/counts"

# pid: the running process of each role (and of the viewer); code: the exit status of each
# role's process, from `wait PID` in this shell (never in a subshell: bash only knows the status
# of its own children) and only once per process; stopped: the roles run.sh had to stop.
declare -A pid=() code=() stopped=() restarts=() restart_at=() died=()
viewer_code=""
collect() {  # role: waits for the process of ROLE (exited, or being stopped), records its status
  local c
  set +e; wait "${pid[$1]}" 2>/dev/null; c=$?; set -e
  if [ "$1" = viewer ]; then viewer_code=$c; else code[$1]=$c; fi
}
running() {  # the roles (and the viewer) whose process has not been collected yet
  local role
  for role in "${!pid[@]}"; do
    if [ "$role" = viewer ]; then [ -z "$viewer_code" ] && echo "$role"; continue; fi
    [ -n "${code[$role]+x}" ] && continue
    [ -n "${restart_at[$role]+x}" ] && continue
    echo "$role"
  done
}
stop_all() {  # stops every service still running (TERM, then KILL after 5 s); records statuses
  local role alive
  local -a left
  # A restart not yet done is cancelled: the role's status is the one it died with.
  for role in "${!restart_at[@]}"; do
    unset "restart_at[$role]"
    code[$role]=${died[$role]}
  done
  mapfile -t left < <(running)
  for role in "${left[@]}"; do
    [ "$role" = viewer ] || stopped[$role]=1
    kill -TERM "${pid[$role]}" 2>/dev/null || true
  done
  for _ in $(seq 1 50); do
    alive=0
    for role in "${left[@]}"; do kill -0 "${pid[$role]}" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && break
    sleep 0.1
  done
  for role in "${left[@]}"; do kill -KILL "${pid[$role]}" 2>/dev/null || true; done
  for role in "${left[@]}"; do collect "$role"; done
}
on_signal() {
  echo >&2
  echo "run.sh: interrupted, stopping the services (logs in $out/logs)" >&2
  stop_all
  exit 130
}
trap on_signal INT TERM
trap stop_all EXIT

# The run's id: every service's DDS entities join the partition uav/RUN_ID, so two runs on one
# domain are as separate as on two domains ($UAV_RUN_ID names it, e.g. for an observer).
run_id="${UAV_RUN_ID:-$(printf '%s-%s-%s' "$name" "$(date +%Y%m%d%H%M%S)" "$$" | tr -c 'A-Za-z0-9._\n-' '_' | cut -c1-64)}"
case "$run_id" in
  ''|*[!A-Za-z0-9._-]*) echo "run.sh: UAV_RUN_ID=$run_id: use 1 to 64 of A-Z a-z 0-9 . _ -" >&2; exit 2 ;;
esac
[ "${#run_id}" -le 64 ] || { echo "run.sh: UAV_RUN_ID is longer than 64 characters" >&2; exit 2; }
start_service() {  # role; the log is appended to, so a restart keeps what came before
  local -a extra=()
  [ "$1" = composed ] && extra=(--roles "$composed_roles")
  "${exe[$1]}" --scenario "$scenario" --domain "$domain" --out "$out" --run-id "$run_id" \
    "${extra[@]}" >>"$out/logs/$1.log" 2>&1 &
  pid[$1]=$!
}
echo "run.sh: $name on DDS domain $domain, run $run_id -> $out"
for role in "${roles[@]}"; do
  : >"$out/logs/$role.log"
  start_service "$role"
  if [ "$role" = composed ]; then
    echo "  $composed_roles: $(basename "${exe[$role]}") (pid ${pid[$role]})"
  else
    echo "  $role: $(basename "${exe[$role]}") (pid ${pid[$role]})"
  fi
done
if [ "$view" -eq 1 ]; then
  "$bin/uav_viewer" --scenario "$scenario" --domain "$domain" --out "$out" --run-id "$run_id" \
    --port "${UAV_VIEW_PORT:-0}" \
    >"$out/logs/viewer.log" 2>&1 &
  pid[viewer]=$!
  for _ in $(seq 1 50); do
    url=$(sed -n 's/^viewer: //p' "$out/logs/viewer.log" 2>/dev/null | head -n 1)
    [ -n "$url" ] && break
    sleep 0.1
  done
  echo "  viewer: ${url:-not listening, see $out/logs/viewer.log} (pid ${pid[viewer]})"
fi

failed="" ended=0
restart_delay="${UAV_RESTART_DELAY:-2}" max_restarts=3
reap() {  # records the exit code of every service that has stopped
  local role c
  for role in "${roles[@]}"; do
    [ -n "${code[$role]+x}" ] && continue
    [ -n "${restart_at[$role]+x}" ] && continue
    if ! kill -0 "${pid[$role]}" 2>/dev/null; then
      collect "$role"; c=${code[$role]}
      # Realtime: a service that dies mid-flight is the failsafe's business; it is restarted
      # after UAV_RESTART_DELAY s (at most 3 times), and the others fly on. Lockstep cannot
      # go on without it: the run fails.
      if [ "$c" -ne 0 ] && [ "$mode" = realtime ] && [ "$ended" -eq 0 ] && [ "$role" != dynamics ] \
         && [ "$role" != recorder ] && [ "$role" != composed ] \
         && [ "${restarts[$role]:-0}" -lt "$max_restarts" ]; then
        unset "code[$role]"
        died[$role]=$c
        restarts[$role]=$(( ${restarts[$role]:-0} + 1 ))
        restart_at[$role]=$(( $(date +%s%N) / 1000000 + restart_delay * 1000 ))
        echo "run.sh: $role died (status $c) at $(cat "$out/progress" 2>/dev/null | cut -d, -f1);" \
             "restarting it in ${restart_delay} s" >&2
        continue
      fi
      if [ "$c" -ne 0 ] && [ -z "$failed" ]; then failed="$role"; fi
    fi
  done
  local now=$(( $(date +%s%N) / 1000000 ))
  for role in "${!restart_at[@]}"; do
    if [ "$ended" -eq 1 ]; then  # the run is over: no restart; the role failed as it died
      unset "restart_at[$role]"
      code[$role]=${died[$role]}
    elif [ "$now" -ge "${restart_at[$role]}" ]; then
      unset "restart_at[$role]"
      start_service "$role"
      echo "run.sh: $role restarted (pid ${pid[$role]})" >&2
    fi
  done
}
interactive=0; [ -t 2 ] && interactive=1
last_print=0
while [ -z "${code[$master]+x}" ]; do
  sleep 0.2
  reap
  [ -n "$failed" ] && break
  if [ -f "$out/progress" ]; then
    now=$(date +%s)
    if [ "$interactive" -eq 1 ]; then
      printf '\r  %s   ' "$(cat "$out/progress" 2>/dev/null)" >&2
    elif [ $((now - last_print)) -ge 5 ]; then
      echo "  $(cat "$out/progress" 2>/dev/null)" >&2; last_print=$now
    fi
  fi
done
[ "$interactive" -eq 1 ] && echo >&2
ended=1
# The others finish on the end-of-run marker; the recorder last, once everyone has flushed.
for _ in $(seq 1 150); do
  reap
  [ "${#code[@]}" -eq "${#roles[@]}" ] && break
  [ -n "$failed" ] && break
  sleep 0.1
done
if [ "${#code[@]}" -ne "${#roles[@]}" ] || [ -n "${pid[viewer]+x}" ]; then
  stop_all
fi
trap - EXIT

[ -f "$out/progress" ] && echo "  $(cat "$out/progress")"
status=0
for role in "${roles[@]}"; do
  c="${code[$role]:-unknown}" what="$role ($(basename "${exe[$role]}"))"
  if [ -n "${stopped[$role]+x}" ] && [ -n "$failed" ]; then
    # Stopped because another service failed: not a failure of its own.
    echo "run.sh: $what stopped after $failed failed (exit status $c)" >&2
  elif [ -n "${stopped[$role]+x}" ]; then
    status=1
    echo "run.sh: $what did not finish after the end of the run, stopped (exit status $c);" \
         "its log:" >&2
    tail -n 5 "$out/logs/$role.log" | sed 's/^/    /' >&2
  elif [ "$c" != 0 ]; then
    status=1
    echo "run.sh: $what failed with exit status $c; its log:" >&2
    tail -n 5 "$out/logs/$role.log" | sed 's/^/    /' >&2
  fi
done
if [ -f "$out/vehicle_state.csv" ] && [ -s "$out/vehicle_state.csv" ]; then
  if "$tools/plot" "$out" >"$out/logs/plot.log" 2>&1; then
    echo "figures: $out/{trajectory,distance,forces,controls}.png"
  else
    echo "run.sh: tools/plot failed (see $out/logs/plot.log)" >&2
  fi
fi
if [ -f "$out/metrics.json" ]; then
  echo "metrics ($out/metrics.json):"
  cat "$out/metrics.json"
fi
exit $status
