#!/usr/bin/env bash
# Flies one scenario: installs what is missing, builds if needed, validates the scenario, starts
# every service it names as its own process (logs in the run directory), shows progress, stops
# everything at the end or on Ctrl-C (no process is left behind) and prints the metrics. With
# --hosts, the services run spread over network namespaces (deploy/hosts.sh), discovering each
# other through a Fast DDS discovery server; the namespaces go with the run.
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
       $(printf '%*s' ${#prog} '') [--hosts 'HOST=ROLE,ROLE... HOST=...' [--loss HOST=P]...]

  SCENARIO   a scenario file, or a name under the scenarios directory (deploy/scenarios/ in the
             source tree, share/uav-follow/scenarios/ installed; default: $default_scenario)
  --out DIR  run directory (default: runs/<scenario>-<date>-<time>, under the source tree, or
             under the current directory when installed)
  --swap ROLE=EXECUTABLE
             play ROLE (dynamics, world, sensors, target, estimator, detector, tracker,
             avoidance, controller, recorder) with another executable: a name in the binary
             directory or a path (world=uav_world_shadow: another walker mover, for tests)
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
  --hosts 'HOST=ROLE,ROLE... HOST=ROLE,...'
             spread the services over hosts: one network namespace per HOST, joined by veth
             links to a bridge (deploy/hosts.sh; needs root), e.g.
               --hosts 'sim=dynamics,sensors,target,recorder companion=controller,avoidance,detector'
             HOST: a lower-case letter, then up to 11 lower-case letters or digits; entries are
             separated by blanks, roles by commas; a HOST may have none ('ground='). A role the
             scenario does not have is skipped (so one placement fits several scenarios); a
             role not placed runs on the first HOST, which also runs the discovery server
             (fastdds discovery, on 10.77.0.1:11811). Every service is then a client of it
             (ROS_DISCOVERY_SERVER), with no multicast, and speaks UDPv4 only, in lockstep too
             (shared memory would bypass the links). Lockstep records the same bytes as on one
             host. Not with --composed (one process is on one host), --secure (the discovery
             server has no identity) or --view (its page is on the loopback of a namespace).
             network.json in the run directory: each host's address, roles and packet counts.
  --loss HOST=P
             with --hosts: drop a share P (0 < P < 1, e.g. 0.1) of the packets entering and of
             those leaving HOST's link, at random (iptables statistic); repeatable
Exit status: 0 when every service succeeded and the vehicle did not crash, 2 for a bad scenario
or option, 3 when the vehicle crashed (metrics.json "verdict": "crashed"), 1 otherwise.
Environment: UAV_RESTART_DELAY (s, default 0: a realtime service that dies is restarted at
once), UAV_SCHED (fifo, the default: realtime runs put dynamics and the control path under
SCHED_FIFO where allowed; normal: never), UAV_DOMAIN, UAV_RUN_ID, UAV_BIN, UAV_SECURITY_DIR;
ROS_DISCOVERY_SERVER (ADDRESS:PORT: every service is a client of that discovery server, as
--hosts makes them; for services spread over machines, see the README).
USAGE
}

scenario="" out="" domain="${UAV_DOMAIN:-0}" build=1 view=0 secure=0 bin="${UAV_BIN:-}" composed=0
figures=1 hosts_spec="" hosts_given=0 composed_given=0
[ "$layout" = source ] || build=0
declare -a swaps=() overrides=() losses=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --out) out="${2:?--out needs a directory}"; shift 2 ;;
    --swap) swaps+=("${2:?--swap needs ROLE=EXECUTABLE}"); shift 2 ;;
    --domain) domain="${2:?--domain needs a number}"; shift 2 ;;
    --bin) bin="${2:?--bin needs a directory}"; shift 2 ;;
    --no-build) build=0; shift ;;
    --view) view=1; shift ;;
    --composed) composed=1 composed_given=1; shift ;;
    --secure) secure=1; shift ;;
    --no-figures) figures=0; shift ;;
    --hosts) hosts_spec="${2?--hosts needs 'HOST=ROLE,ROLE... HOST=...'}" hosts_given=1; shift 2 ;;
    --loss) losses+=("${2:?--loss needs HOST=P}"); shift 2 ;;
    --duration) overrides+=(--duration "${2:?--duration needs seconds}"); shift 2 ;;
    --set) overrides+=(--set "${2:?--set needs SECTION.KEY=VALUE}"); shift 2 ;;
    -*) echo "run.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) [ -z "$scenario" ] || { echo "run.sh: one scenario only ($scenario, $1)" >&2; exit 2; }
       scenario="$1"; shift ;;
  esac
done
[ -n "$scenario" ] || scenario="$default_scenario"
case "$domain" in ''|*[!0-9]*) echo "run.sh: --domain $domain is not a number" >&2; exit 2 ;; esac
if [ "$hosts_given" -eq 1 ]; then
  # What a run over hosts cannot do, refused before anything is built or started.
  [ "$composed_given" -eq 0 ] || { echo "run.sh: --hosts and --composed: a composed process is" \
    "one process, on one host; over hosts every role runs as its own process" >&2; exit 2; }
  [ "$secure" -eq 0 ] || { echo "run.sh: --hosts and --secure: the discovery server of a run" \
    "over hosts has no DDS Security identity, and a secure participant talks to none without" >&2
    exit 2; }
  [ "$view" -eq 0 ] || { echo "run.sh: --hosts and --view: the viewer serves its page on the" \
    "loopback of the host it runs on, a network namespace nothing else can reach" >&2; exit 2; }
elif [ "${#losses[@]}" -gt 0 ]; then
  echo "run.sh: --loss ${losses[0]}: only with --hosts (the loss is on a host's link)" >&2
  exit 2
fi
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
# The namespaces of --hosts: this script's neighbour in the source tree, else the data's copy.
if [ "$layout" = source ]; then hosts_sh="$here/hosts.sh"; else hosts_sh="$data/tools/hosts.sh"; fi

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
if [ "$(sed -n 's/^composed=//p' <<<"$info")" = 1 ]; then
  if [ "$hosts_given" -eq 1 ]; then
    echo "run.sh: --hosts: $scenario has run.composed: true; a composed process is one process," \
         "on one host (--set run.composed=false flies it over hosts)" >&2
    exit 2
  fi
  composed=1
fi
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

# --hosts: which host each role runs on. Checked whole before anything is made.
declare -A host_of=() host_roles=() host_loss=() host_ns=() host_addr=()
declare -a host_names=()
if [ "$hosts_given" -eq 1 ]; then
  declare -A known_role=() placed=()
  while IFS=$'\t' read -r known _; do known_role[$known]=1; done < <("$bin/uav_scenario" roles)
  read -r -a entries <<<"$hosts_spec"
  [ "${#entries[@]}" -gt 0 ] || { echo "run.sh: --hosts '$hosts_spec' names no host" \
                                        "(HOST=ROLE,ROLE... HOST=...)" >&2; exit 2; }
  for entry in "${entries[@]}"; do
    case "$entry" in
      *=*) ;;
      *) echo "run.sh: --hosts: '$entry' is not HOST=ROLE,ROLE... (e.g. companion=controller)" >&2
         exit 2 ;;
    esac
    h="${entry%%=*}" list="${entry#*=}"
    if ! [[ "$h" =~ ^[a-z][a-z0-9]{0,11}$ ]]; then
      echo "run.sh: --hosts: host '$h' (in '$entry'): use a lower-case letter, then up to 11" \
           "lower-case letters or digits" >&2
      exit 2
    fi
    if [ -n "${host_roles[$h]+x}" ]; then
      echo "run.sh: --hosts: host '$h' is named twice" >&2; exit 2
    fi
    host_names+=("$h") host_roles[$h]=""
    IFS=, read -r -a listed <<<"$list"
    for r in "${listed[@]}"; do
      [ -n "$r" ] || continue
      if [ -z "${known_role[$r]+x}" ]; then
        echo "run.sh: --hosts: '$entry': no role '$r' (roles: ${!known_role[*]})" >&2; exit 2
      fi
      if [ -n "${placed[$r]+x}" ]; then
        echo "run.sh: --hosts: role '$r' is placed on ${placed[$r]} and on $h" >&2; exit 2
      fi
      placed[$r]=$h
    done
  done
  [ "${#host_names[@]}" -le 200 ] || { echo "run.sh: --hosts: ${#host_names[@]} hosts; at most" \
                                             "200" >&2; exit 2; }
  # A role not placed runs on the first host, which also runs the discovery server. A placed
  # role the scenario does not have is skipped.
  for role in "${roles[@]}"; do
    h="${placed[$role]:-${host_names[0]}}"
    host_of[$role]=$h
    host_roles[$h]="${host_roles[$h]:+${host_roles[$h]} }$role"
  done
  for loss in "${losses[@]}"; do
    h="${loss%%=*}" p="${loss#*=}"
    if [ "$h" = "$loss" ] || [ -z "${host_roles[$h]+x}" ]; then
      echo "run.sh: --loss $loss: HOST=P with HOST one of --hosts (${host_names[*]})" >&2; exit 2
    fi
    if ! [[ "$p" =~ ^[0-9]*\.?[0-9]+$ ]] || ! awk -v p="$p" 'BEGIN { exit !(p > 0 && p < 1) }'; then
      echo "run.sh: --loss $loss: P is the share of the packets dropped, 0 < P < 1 (e.g. 0.1)" >&2
      exit 2
    fi
    host_loss[$h]=$p
  done
  # Namespaces need root; the discovery server, Fast DDS's tool (Debian: fastdds-tools).
  if ! "$hosts_sh" check; then exit 2; fi
  if ! command -v fastdds >/dev/null 2>&1; then
    echo "run.sh: --hosts needs Fast DDS's discovery server, 'fastdds' (Debian package" \
         "fastdds-tools; deploy/install-deps.sh installs it)" >&2
    exit 2
  fi
fi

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
# Beside the file, the scenario as resolved (every key, defaults included) for the tools.
if out_error=$( { mkdir -p "$logs" && cp "$scenario" "$out/scenario.yaml" &&
                  "$bin/uav_scenario" resolve "$scenario" >"$out/scenario.json" &&
                  : >"$logs/.written" && rm -f "$logs/.written"; } 2>&1 ); then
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
# --hosts: the set of namespaces (net_id) and the discovery server (ds_pid, the leader of its own
# process group: the fastdds tool and the server it starts), removed on every way out.
net_id="" ds_pid="" ds_died=""
network_down() {
  [ -n "$net_id" ] || return 0
  if [ -n "$ds_pid" ]; then
    kill -TERM -- "-$ds_pid" 2>/dev/null || kill -TERM "$ds_pid" 2>/dev/null || true
    for _ in $(seq 1 30); do kill -0 "$ds_pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL -- "-$ds_pid" 2>/dev/null || true
    set +e; wait "$ds_pid" 2>/dev/null; set -e
    ds_pid=""
  fi
  # Also stops anything left in the namespaces, then removes them with their links and rules.
  "$hosts_sh" down "$net_id" ||
    echo "run.sh: could not remove every namespace of $net_id (see: $hosts_sh list)" >&2
  net_id=""
}
trap on_signal INT TERM
trap 'stop_all; network_down' EXIT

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
  local -a extra=() prefix=() netns=()
  local log_fd
  # The copier is this shell's child (not the service's), so run.sh can wait for its last lines.
  exec {log_fd}> >(log_lines "$1" "$logs/$1.log")
  loggers+=("$!")
  [ "$1" = composed ] && extra=(--roles "$composed_roles")
  case "$1" in
    dynamics|sensors|estimator|detector|tracker|avoidance|controller|composed) prefix=("${fifo[@]}") ;;
  esac
  # --hosts: in the namespace of its host (ip netns exec execs the service: the pid is its own).
  [ -z "${host_of[$1]+x}" ] || netns=(ip netns exec "${host_ns[${host_of[$1]}]}")
  "${netns[@]}" "${prefix[@]}" "${exe[$1]}" --scenario "$scenario" --domain "$domain" --out "$out" \
    --run-id "$run_id" "${extra[@]}" >&"$log_fd" 2>&1 {log_fd}>&- &
  pid[$1]=$!
  exec {log_fd}>&-
}
# The discovery server of --hosts, in the namespace of the first host, the leader of a process group
# of its own (the fastdds tool runs the server as its child). Under SCHED_FIFO above the services
# where allowed (in both modes; UAV_SCHED=normal: never): it blocks but for discovery, and Fast DDS
# 2.9.1's server aborts on an assertion (OutputTrafficManager, "it != collection_.end()") when a
# thread of it is held up between taking a new client into its database and opening the sockets
# to that client, which busy services on two cores did. Returns once it listens, or fails.
start_discovery() {
  local ds_fd
  local -a rt=()
  if [ "$sched" = fifo ] && command -v chrt >/dev/null && chrt -f 11 true 2>/dev/null; then
    rt=(chrt -f 11)
  fi
  exec {ds_fd}> >(log_lines discovery "$logs/discovery.log")
  loggers+=("$!")
  ip netns exec "${host_ns[$ds_host]}" setsid "${rt[@]}" fastdds discovery -i 0 -l "$ds_addr" \
    -p "$ds_port" -x "uav_discovery_server@$qos_xml" >&"$ds_fd" 2>&1 {ds_fd}>&- &
  ds_pid=$!
  exec {ds_fd}>&-
  for _ in $(seq 1 100); do
    grep -q 'Server is running' "$logs/discovery.log" 2>/dev/null && return 0
    kill -0 "$ds_pid" 2>/dev/null || return 1
    sleep 0.1
  done
  return 1
}
echo "run.sh: $name on DDS domain $domain, run $run_id -> $out"
# --hosts: the namespaces (names unique per run: this script's pid and a random part), the loss
# rules, and the discovery server on the first host; every service is then its client.
ds_port=11811
if [ "$hosts_given" -eq 1 ]; then
  net_id="uav-$$-$(od -An -N3 -tx1 /dev/urandom | tr -d ' \n')"
  if ! net_out=$("$hosts_sh" up "$net_id" "${host_names[@]}"); then
    echo "run.sh: could not make the hosts of --hosts" >&2
    exit 1
  fi
  while read -r h ns addr; do host_ns[$h]=$ns host_addr[$h]=$addr; done <<<"$net_out"
  ds_host="${host_names[0]}" ds_addr="${host_addr[${host_names[0]}]}"
  "$hosts_sh" count-server "$net_id" "$ds_port"
  for h in "${host_names[@]}"; do
    [ -z "${host_loss[$h]+x}" ] || "$hosts_sh" loss "$net_id" "$h" "${host_loss[$h]}"
  done
  # The server's own profile is in the profiles file the services read (UDPv4 only).
  qos_xml="$bin/../share/uav-follow/qos/profiles.xml"
  [ -f "$qos_xml" ] || qos_xml="$root/deploy/qos/profiles.xml"
  : >"$logs/discovery.log" 2>/dev/null || true
  if ! start_discovery; then
    echo "run.sh: the discovery server (fastdds discovery -i 0 -l $ds_addr -p $ds_port -x" \
         "uav_discovery_server@$qos_xml) did not start; its log:" >&2
    log_tail discovery
    exit 1
  fi
  export ROS_DISCOVERY_SERVER="$ds_addr:$ds_port"
  echo "  discovery server: fastdds discovery on $ds_host, $ds_addr:$ds_port (pid $ds_pid)"
  for h in "${host_names[@]}"; do
    echo "  host $h: ${host_addr[$h]}, namespace ${host_ns[$h]}${host_loss[$h]:+, loss ${host_loss[$h]}}"
  done
fi
if [ "$hosts_given" -eq 0 ] && [ -n "${ROS_DISCOVERY_SERVER:-}" ]; then
  echo "run.sh: ROS_DISCOVERY_SERVER=$ROS_DISCOVERY_SERVER: every service is a client of that" \
       "discovery server, UDPv4 only (unset it to discover by multicast)" >&2
fi
for role in "${roles[@]}"; do
  : >"$logs/$role.log" 2>/dev/null || true
  start_service "$role"
  where=""
  [ -z "${host_of[$role]+x}" ] || where=" on ${host_of[$role]}"
  if [ "$role" = composed ]; then
    echo "  $composed_roles: $(basename "${exe[$role]}") (pid ${pid[$role]})"
  else
    echo "  $role: $(basename "${exe[$role]}") (pid ${pid[$role]})$where"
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
  # A discovery server that dies fails the run, which goes on: the services matched already talk
  # on without it (a lockstep run past readiness ends as it would have), but one (re)started
  # after it could not join. (A restarted server does not bring them back: its clients ignore the
  # sequence numbers it starts again from.)
  if [ -n "$ds_pid" ] && ! kill -0 "$ds_pid" 2>/dev/null; then
    set +e; wait "$ds_pid" 2>/dev/null; ds_died=$?; set -e
    echo "run.sh: the discovery server exited (status $ds_died) at" \
         "$(cut -d, -f1 "$out/progress" 2>/dev/null || echo "the start"); the services go on" \
         "without it, none can join; its log:" >&2
    log_tail discovery
    ds_pid=""
  fi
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
# --hosts: what went over the links, read before the namespaces go.
if [ -n "$net_id" ]; then
  if counters=$("$hosts_sh" counters "$net_id"); then
    {
      printf '{\n  "namespaces": "%s",\n' "$net_id"
      printf '  "discovery_server": {"host": "%s", "address": "%s", "port": %s},\n' \
        "$ds_host" "$ds_addr" "$ds_port"
      printf '  "hosts": [\n'
      sep=""
      while read -r h ns addr rest; do
        printf '%s    {"host": "%s", "namespace": "%s", "address": "%s", "roles": [%s], "loss": %s' \
          "$sep" "$h" "$ns" "$addr" \
          "$(for r in ${host_roles[$h]}; do printf '"%s",' "$r"; done | sed 's/,$//')" \
          "${host_loss[$h]:-0}"
        for kv in $rest; do printf ', "%s": %s' "${kv%%=*}" "${kv#*=}"; done
        printf '}'
        sep=$',\n'
      done <<<"$counters"
      printf '\n  ]\n}\n'
    } >"$out/network.json" 2>/dev/null || echo "run.sh: cannot write $out/network.json" >&2
    echo "network ($out/network.json):"
    while read -r h ns addr rest; do
      echo "  $h ($addr): ${host_roles[$h]:-no role}; $rest"
    done <<<"$counters"
  fi
  network_down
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
if [ -n "$viewer_code" ] && [ "$viewer_code" != 0 ]; then
  status=1
  echo "run.sh: the viewer (uav_viewer) died with exit status $viewer_code$( [ "$viewer_code" -gt 128 ] \
       && echo " (signal $((viewer_code - 128)))"); its log:" >&2
  log_tail viewer
fi
if [ -n "$ds_died" ]; then
  status=1
  echo "run.sh: the discovery server exited during the run (status $ds_died; log:" \
       "$logs/discovery.log)" >&2
fi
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
  # Read from metrics.json's fields (the verdict, each crash event's), never from its text: one
  # line per crash event. Exit status 3: crashed; 0: not; else metrics.json is unreadable.
  set +e
  python3 - "$out/metrics.json" >&2 <<'PY'
import json, sys

m = json.load(open(sys.argv[1]))
if m.get("verdict") != "crashed":
    sys.exit(0)
events = m.get("crash_events") or []


def num(v, fmt):
    return "?" if not isinstance(v, (int, float)) else fmt % v


vehicles = sorted({c.get("vehicle_id") for c in events if c.get("vehicle_id") is not None})
who = ("the vehicle" if len(vehicles) <= 1 else
       "vehicles %s" % ", ".join(str(v) for v in vehicles))
print("run.sh: %s crashed (%d crash event%s):" % (who, len(events), "" if len(events) == 1 else "s"))
for c in events:
    hit = c.get("hit") or "?"
    if isinstance(c.get("hit_index"), int) and c["hit_index"] >= 0:
        hit += " %d" % c["hit_index"]
    p = (list(c.get("position_m") or []) + [None] * 3)[:3]
    print("    at %s s: vehicle %s %s, hit %s at %s m/s (clearance %s m at %s, %s, %s m)" % (
        num(c.get("time_s"), "%.2f"), c.get("vehicle_id", "?"), c.get("kind", "crash"), hit,
        num(c.get("speed_mps"), "%.2f"), num(c.get("clearance_m"), "%.3f"),
        *(num(x, "%.2f") for x in p)))
if not events:
    print("    metrics.json has the verdict crashed but no crash event")
sys.exit(3)
PY
  c=$?
  set -e
  if [ "$c" -eq 3 ]; then
    [ "$status" -ne 0 ] || status=3
  elif [ "$c" -ne 0 ]; then
    echo "run.sh: cannot read the verdict of $out/metrics.json" >&2
    status=1
  fi
fi
exit $status
