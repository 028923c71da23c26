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
       $(printf '%*s' ${#prog} '') [--duration S] [--set SECTION.KEY=VALUE]...
       $(printf '%*s' ${#prog} '') [--composed] [--secure] [--bin DIR] [--no-figures] [--no-build]

  SCENARIO   a scenario file, or a name under the scenarios directory (deploy/scenarios/ in the
             source tree, share/uav-follow/scenarios/ installed; default: $default_scenario)
  --out DIR  run directory (default: runs/<scenario>-<date>-<time>, under the source tree, or
             under the current directory when installed)
  --swap ROLE=EXECUTABLE
             play ROLE (dynamics, sensors, target, estimator, detector, tracker, avoidance,
             controller, recorder) with another executable: a name in the binary directory or
             a path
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
  --duration S
             fly S seconds (run.duration_s)
  --set SECTION.KEY=VALUE
             override one key of the scenario, e.g. --set run.csv=false --set
             controller.hold=2.0 (VALUE is YAML); the result is checked as a file is, and the
             run directory keeps it as scenario.yaml
  --no-figures
             draw no figures and no report page (tools/plot and tools/report can, later)
  --no-build skip the dependency check and the build (an installed run.sh never builds)
Exit status: 0 when every service succeeded and the vehicle did not crash, 2 for a bad scenario
or option, 3 when the vehicle crashed (metrics.json "verdict": "crashed"), 1 otherwise.
Environment: UAV_RESTART_DELAY (s, default 0: a realtime service that dies is restarted at
once), UAV_SCHED (fifo, the default: realtime runs put dynamics and the control path under
SCHED_FIFO where allowed; normal: never), UAV_DOMAIN, UAV_RUN_ID, UAV_BIN, UAV_SECURITY_DIR.
USAGE
}

scenario="" out="" domain="${UAV_DOMAIN:-0}" build=1 view=0 secure=0 bin="${UAV_BIN:-}" composed=0
figures=1
[ "$layout" = source ] || build=0
declare -a swaps=() overrides=()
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
    --no-figures) figures=0; shift ;;
    --duration) overrides+=(--duration "${2:?--duration needs seconds}"); shift 2 ;;
    --set) overrides+=(--set "${2:?--set needs SECTION.KEY=VALUE}"); shift 2 ;;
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
# Overrides: the scenario with them applied, checked as a file is, is what the run flies (and
# what its directory keeps as scenario.yaml).
if [ "${#overrides[@]}" -gt 0 ]; then
  derived_dir=$(mktemp -d "${TMPDIR:-/tmp}/uav-scenario.XXXXXX")
  derived="$derived_dir/$(basename "$scenario")"
  if ! "$bin/uav_scenario" derive "$scenario" "$derived" "${overrides[@]}"; then
    rm -rf "$derived_dir"
    exit 2
  fi
  scenario="$derived"
fi
info=$("$bin/uav_scenario" info "$scenario")  # read once: each call loads the scenario
name=$(sed -n 's/^name=//p' <<<"$info")
mode=$(sed -n 's/^mode=//p' <<<"$info")
[ "$(sed -n 's/^composed=//p' <<<"$info")" = 1 ] && composed=1
csv=$(sed -n 's/^csv=//p' <<<"$info")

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
# The run directory and its logs/. A directory that cannot be made or written (read-only, a full
# disk) must not take the services' output with it: their logs then go to a temporary directory
# named here, and the run goes on only to fail with the recorder's own error, which names the file
# it could not write and why.
case "$out" in /*) ;; *) out="$PWD/$out" ;; esac
logs="$out/logs"
if out_error=$( { mkdir -p "$logs" && cp "$scenario" "$out/scenario.yaml" && : >"$logs/.written" &&
                  rm -f "$logs/.written"; } 2>&1 ); then
  out=$(cd "$out" && pwd) logs="$out/logs"
  rm -f "$out/progress" "$out/metrics.json"
  rm -rf "$out/counts"
  # With overrides the run flies its directory's copy (run.name keeps the scenario's name).
  if [ -n "${derived_dir:-}" ]; then scenario="$out/scenario.yaml"; rm -rf "$derived_dir"; fi
else
  logs=$(mktemp -d "${TMPDIR:-/tmp}/uav-run-logs.XXXXXX")
  echo "run.sh: cannot write the run directory $out: ${out_error##*: }; the services' logs go" \
       "to $logs instead" >&2
fi
# A log that stops taking lines mid-run (the disk filled up) goes on here, and on the terminal.
spill="${TMPDIR:-/tmp}/uav-run-$$-spilled-logs"
# Copies a service's output (stdout and stderr) to its log, line by line. A line the log does not
# take (a full disk) goes to the terminal instead, and to the spill directory, after a line naming
# the log and the cause: a service's last words (the recorder's "No space left on device") are
# never lost with the disk they could not be written to.
log_lines() {  # role log
  # It ends when its service's output does, after the last line, and never before: a copier
  # gone would kill its service with SIGPIPE.
  trap '' INT TERM PIPE
  set +e
  local line why="" spilled="$spill/$1.log"
  while IFS= read -r line || [ -n "$line" ]; do
    if [ -z "$why" ]; then
      { printf '%s\n' "$line" >>"$2"; } 2>/dev/null && continue
      why=$( { printf '%s\n' "$line" >>"$2"; } 2>&1 ) && { why=""; continue; }
      mkdir -p "$spill" 2>/dev/null || spilled=""
      echo "run.sh: cannot write $2: ${why##*: }; the rest of the $1 log goes here" \
           "${spilled:+and to $spilled}" >&2
    fi
    printf '  %s| %s\n' "$1" "$line" >&2
    [ -z "$spilled" ] || printf '%s\n' "$line" >>"$spilled" 2>/dev/null || true
  done
}
log_tail() {  # role: the last lines of its log, from the spill directory if it went on there
  local log="$logs/$1.log"
  [ -f "$spill/$1.log" ] && log="$spill/$1.log"
  tail -n 5 "$log" 2>/dev/null | sed 's/^/    /' >&2 || true
}
declare -a loggers=()
wait_logs() {  # the log copiers end once their service's output has: lets them write the last lines
  local p alive
  for _ in $(seq 1 30); do
    alive=0
    for p in "${loggers[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && return 0
    sleep 0.1
  done
}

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
  echo "run.sh: interrupted, stopping the services (logs in $logs)" >&2
  stop_all
  wait_logs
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
# Realtime: dynamics and the control path (sensors, estimator, detector, tracker, avoidance,
# controller, or the one composed process) run under SCHED_FIFO where the OS allows it (root, or
# CAP_SYS_NICE), so that other work on the machine cannot hold a tick or a command back.
# UAV_SCHED=normal leaves them to the normal scheduler. Their threads inherit the policy; every
# one of them blocks between ticks.
declare -a fifo=()
sched="${UAV_SCHED:-fifo}"
case "$sched" in fifo|normal) ;; *) echo "run.sh: UAV_SCHED=$sched: use fifo or normal" >&2; exit 2 ;; esac
if [ "$mode" = realtime ] && [ "$sched" = fifo ]; then
  if command -v chrt >/dev/null && chrt -f 10 true 2>/dev/null; then
    fifo=(chrt -f 10)
    echo "run.sh: realtime scheduling: SCHED_FIFO priority 10 for dynamics and the control path"
  else
    echo "run.sh: realtime scheduling is not allowed here (needs root or CAP_SYS_NICE):" \
         "a loaded machine can delay ticks" >&2
  fi
fi
start_service() {  # role; the log is appended to, so a restart keeps what came before
  local -a extra=() prefix=()
  local log_fd
  # The copier is this shell's child (not the service's), so run.sh can wait for its last lines.
  exec {log_fd}> >(log_lines "$1" "$logs/$1.log")
  loggers+=("$!")
  [ "$1" = composed ] && extra=(--roles "$composed_roles")
  case "$1" in
    dynamics|sensors|estimator|detector|tracker|avoidance|controller|composed) prefix=("${fifo[@]}") ;;
  esac
  "${prefix[@]}" "${exe[$1]}" --scenario "$scenario" --domain "$domain" --out "$out" --run-id "$run_id" \
    "${extra[@]}" >&"$log_fd" 2>&1 {log_fd}>&- &
  pid[$1]=$!
  exec {log_fd}>&-
}
echo "run.sh: $name on DDS domain $domain, run $run_id -> $out"
for role in "${roles[@]}"; do
  : >"$logs/$role.log" 2>/dev/null || true
  start_service "$role"
  if [ "$role" = composed ]; then
    echo "  $composed_roles: $(basename "${exe[$role]}") (pid ${pid[$role]})"
  else
    echo "  $role: $(basename "${exe[$role]}") (pid ${pid[$role]})"
  fi
done
if [ "$view" -eq 1 ]; then
  : >"$logs/viewer.log" 2>/dev/null || true
  exec {view_fd}> >(log_lines viewer "$logs/viewer.log")
  loggers+=("$!")
  "$bin/uav_viewer" --scenario "$scenario" --domain "$domain" --out "$out" --run-id "$run_id" \
    --port "${UAV_VIEW_PORT:-0}" --foxglove-port "${UAV_FOXGLOVE_PORT:-0}" \
    >&"$view_fd" 2>&1 {view_fd}>&- &
  pid[viewer]=$!
  exec {view_fd}>&-
  for _ in $(seq 1 50); do  # the page's line comes first: once Foxglove's is there, so is it
    fox=$(sed -n 's/^foxglove: //p' "$logs/viewer.log" 2>/dev/null | head -n 1)
    url=$(sed -n 's/^viewer: //p' "$logs/viewer.log" 2>/dev/null | head -n 1)
    [ -n "$fox" ] && break
    sleep 0.1
  done
  echo "  viewer: ${url:-not listening, see $logs/viewer.log} (pid ${pid[viewer]})"
  echo "  foxglove: ${fox:-not listening, see $logs/viewer.log}"
fi

failed="" ended=0
# A realtime service that dies is restarted after UAV_RESTART_DELAY s: by default at once, well
# inside vehicle.motor_timeout_s (0.5 s), so the motors never stop for a controller that died.
restart_delay="${UAV_RESTART_DELAY:-0}" max_restarts=3
case "$restart_delay" in
  ''|*[!0-9.]*|*.*.*) echo "run.sh: UAV_RESTART_DELAY=$restart_delay is not a number of seconds" >&2
                      exit 2 ;;
esac
restart_ms=$(awk -v d="$restart_delay" 'BEGIN { printf "%d", d * 1000 }')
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
        restart_at[$role]=$(( $(date +%s%N) / 1000000 + restart_ms ))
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
# Realtime: a dead service is seen within 50 ms (its restart races the motor timeout).
poll=0.2; [ "$mode" = realtime ] && poll=0.05
while [ -z "${code[$master]+x}" ]; do
  sleep "$poll"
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
wait_logs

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
    log_tail "$role"
  elif [ "$c" != 0 ]; then
    status=1
    echo "run.sh: $what failed with exit status $c; its log:" >&2
    log_tail "$role"
  fi
done
# A recorder that failed by itself (a full disk) left cut files: nothing is drawn from them.
if [ "${code[recorder]:-0}" != 0 ] && [ -z "${stopped[recorder]+x}" ]; then
  figures=0
  echo "figures: none (the recorder failed)"
fi
if [ "$figures" -eq 0 ]; then
  :  # --no-figures: neither the figures nor the report page (a sweep's runs)
elif [ -f "$out/vehicle_state.csv" ] && [ -s "$out/vehicle_state.csv" ]; then
  if "$tools/plot" "$out" >"$logs/plot.log" 2>&1; then
    if [ -f "$out/estimation.png" ]; then
      echo "figures: $out/{trajectory,distance,forces,controls,estimation}.png"
    else
      echo "figures: $out/{trajectory,distance,forces,controls}.png"
    fi
  else
    echo "run.sh: tools/plot failed (see $logs/plot.log)" >&2
  fi
elif [ "$csv" = 0 ]; then
  echo "figures: none (run.csv is off; run.mcap holds every message)"
fi
# The page of the run: verdict, metrics, figures, failsafe stages, events, log warnings, scenario.
if [ "$figures" -eq 1 ] && [ -w "$out" ] && [ -f "$out/scenario.yaml" ]; then
  if "$tools/report" "$out" >"$logs/report.log" 2>&1; then
    echo "report: $out/report.html"
  else
    echo "run.sh: tools/report failed (see $logs/report.log)" >&2
  fi
fi
if [ -f "$out/metrics.json" ]; then
  echo "metrics ($out/metrics.json):"
  cat "$out/metrics.json"
  # The services may all have succeeded while the vehicle did not: a crash is the run's result.
  if grep -q '^  "verdict": "crashed"' "$out/metrics.json"; then
    echo "run.sh: the vehicle crashed:" >&2
    sed -n 's/^    {"tick": [0-9]*, "time_s": \([^,]*\), .*"text": "\(.*\)"}.*/    at \1 s: \2/p' \
      "$out/metrics.json" >&2
    [ "$status" -ne 0 ] || status=3
  fi
fi
exit $status
