#!/usr/bin/env bash
# Flies one scenario: installs what is missing, builds if needed, validates the scenario, starts
# every service it names as its own process (logs in the run directory), shows progress, stops
# everything at the end or on Ctrl-C (no process is left behind) and prints the metrics.
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
default_scenario=scenario3_heuristics

usage() {
  cat <<USAGE
usage: deploy/run.sh [SCENARIO] [--out DIR] [--swap ROLE=EXECUTABLE]... [--domain N] [--view]
                     [--secure] [--no-build]

  SCENARIO   a scenario file, or a name under deploy/scenarios/ (default: $default_scenario)
  --out DIR  run directory (default: runs/<scenario>-<date>-<time>)
  --swap ROLE=EXECUTABLE
             play ROLE (dynamics, sensors, target, avoidance, controller, recorder) with another
             executable: a name under build/bin or a path
  --domain N DDS domain id (default: \$UAV_DOMAIN, else 0)
  --view     also start the live view (uav_viewer) and print its address (loopback only)
  --secure   DDS Security: authentication, access control and encryption, with the keys of
             deploy/security/make-keys.sh (made in build/security if missing)
  --no-build skip the dependency check and the build
Exit status: 0 when every service succeeded, 2 for a bad scenario or option, 1 otherwise.
USAGE
}

scenario="" out="" domain="${UAV_DOMAIN:-0}" build=1 view=0 secure=0
declare -a swaps=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --out) out="${2:?--out needs a directory}"; shift 2 ;;
    --swap) swaps+=("${2:?--swap needs ROLE=EXECUTABLE}"); shift 2 ;;
    --domain) domain="${2:?--domain needs a number}"; shift 2 ;;
    --no-build) build=0; shift ;;
    --view) view=1; shift ;;
    --secure) secure=1; shift ;;
    -*) echo "run.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) [ -z "$scenario" ] || { echo "run.sh: one scenario only ($scenario, $1)" >&2; exit 2; }
       scenario="$1"; shift ;;
  esac
done
[ -n "$scenario" ] || scenario="$default_scenario"
if [ ! -f "$scenario" ]; then
  for candidate in "$root/deploy/scenarios/$scenario" "$root/deploy/scenarios/$scenario.yaml"; do
    if [ -f "$candidate" ]; then scenario="$candidate"; break; fi
  done
fi
if [ ! -f "$scenario" ]; then
  echo "run.sh: no scenario file '$scenario' (nor deploy/scenarios/$scenario.yaml)" >&2
  exit 2
fi
scenario=$(cd "$(dirname "$scenario")" && pwd)/$(basename "$scenario")
case "$domain" in ''|*[!0-9]*) echo "run.sh: --domain $domain is not a number" >&2; exit 2 ;; esac

bin="$root/build/bin"
if [ "$build" -eq 1 ]; then
  "$root/deploy/install-deps.sh"
  if [ ! -f "$root/build/CMakeCache.txt" ]; then
    cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  fi
  if ! cmake --build "$root/build" -- -j"$(nproc)" >"$root/build/last-build.log" 2>&1; then
    tail -n 30 "$root/build/last-build.log" >&2
    echo "run.sh: the build failed (full log: build/last-build.log)" >&2
    exit 1
  fi
fi

# The scenario is refused before any service starts.
if ! "$bin/uav_scenario" check "$scenario"; then exit 2; fi
name=$("$bin/uav_scenario" info "$scenario" | sed -n 's/^name=//p')
mode=$("$bin/uav_scenario" info "$scenario" | sed -n 's/^mode=//p')

declare -A exe=()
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
  exe[$role]="$executable"
done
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
  keys="${UAV_SECURITY_DIR:-$root/build/security}"
  if [ ! -f "$keys/governance.p7s" ]; then
    "$root/deploy/security/make-keys.sh" "$keys" >/dev/null || {
      echo "run.sh: could not make the security keys in $keys" >&2; exit 1; }
  fi
  export UAV_SECURITY_DIR="$keys"
fi

[ -n "$out" ] || out="$root/runs/$name-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$out/logs"
out=$(cd "$out" && pwd)
cp "$scenario" "$out/scenario.yaml"
rm -f "$out/progress" "$out/metrics.json"
rm -rf "$out/counts"

declare -A pid=()
stop_all() {
  local p
  for p in "${pid[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for _ in $(seq 1 50); do
    local alive=0
    for p in "${pid[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && break
    sleep 0.1
  done
  for p in "${pid[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
on_signal() {
  echo >&2
  echo "run.sh: interrupted, stopping the services (logs in $out/logs)" >&2
  stop_all
  exit 130
}
trap on_signal INT TERM
trap stop_all EXIT

start_service() {  # role; the log is appended to, so a restart keeps what came before
  "${exe[$1]}" --scenario "$scenario" --domain "$domain" --out "$out" >>"$out/logs/$1.log" 2>&1 &
  pid[$1]=$!
}
echo "run.sh: $name on DDS domain $domain -> $out"
for role in "${roles[@]}"; do
  : >"$out/logs/$role.log"
  start_service "$role"
  echo "  $role: $(basename "${exe[$role]}") (pid ${pid[$role]})"
done
if [ "$view" -eq 1 ]; then
  "$bin/uav_viewer" --scenario "$scenario" --domain "$domain" --out "$out" --port "${UAV_VIEW_PORT:-0}" \
    >"$out/logs/viewer.log" 2>&1 &
  pid[viewer]=$!
  for _ in $(seq 1 50); do
    url=$(sed -n 's/^viewer: //p' "$out/logs/viewer.log" 2>/dev/null | head -n 1)
    [ -n "$url" ] && break
    sleep 0.1
  done
  echo "  viewer: ${url:-not listening, see $out/logs/viewer.log} (pid ${pid[viewer]})"
fi

declare -A code=() restarts=() restart_at=()
failed="" ended=0
restart_delay="${UAV_RESTART_DELAY:-2}" max_restarts=3
reap() {  # records the exit code of every service that has stopped
  local role c
  for role in "${roles[@]}"; do
    [ -n "${code[$role]+x}" ] && continue
    [ -n "${restart_at[$role]+x}" ] && continue
    if ! kill -0 "${pid[$role]}" 2>/dev/null; then
      set +e; wait "${pid[$role]}"; c=$?; set -e
      # Realtime: a service that dies mid-flight is the failsafe's business; it is restarted
      # after UAV_RESTART_DELAY s (at most 3 times), and the others fly on. Lockstep cannot
      # go on without it: the run fails.
      if [ "$c" -ne 0 ] && [ "$mode" = realtime ] && [ "$ended" -eq 0 ] && [ "$role" != dynamics ] \
         && [ "$role" != recorder ] && [ "${restarts[$role]:-0}" -lt "$max_restarts" ]; then
        restarts[$role]=$(( ${restarts[$role]:-0} + 1 ))
        restart_at[$role]=$(( $(date +%s%N) / 1000000 + restart_delay * 1000 ))
        echo "run.sh: $role died (status $c) at $(cat "$out/progress" 2>/dev/null | cut -d, -f1);" \
             "restarting it in ${restart_delay} s" >&2
        continue
      fi
      code[$role]=$c
      if [ "$c" -ne 0 ] && [ -z "$failed" ]; then failed="$role"; fi
    fi
  done
  local now=$(( $(date +%s%N) / 1000000 ))
  for role in "${!restart_at[@]}"; do
    if [ "$now" -ge "${restart_at[$role]}" ]; then
      unset "restart_at[$role]"
      start_service "$role"
      echo "run.sh: $role restarted (pid ${pid[$role]})" >&2
    fi
  done
}
interactive=0; [ -t 2 ] && interactive=1
last_print=0
while [ -z "${code[dynamics]+x}" ]; do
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
  reap
fi
trap - EXIT

[ -f "$out/progress" ] && echo "  $(cat "$out/progress")"
status=0
for role in "${roles[@]}"; do
  c="${code[$role]:-killed}"
  if [ "$c" != 0 ]; then
    status=1
    echo "run.sh: $role ($(basename "${exe[$role]}")) failed with exit status $c; its log:" >&2
    tail -n 5 "$out/logs/$role.log" | sed 's/^/    /' >&2
  fi
done
if [ -f "$out/vehicle_state.csv" ] && [ -s "$out/vehicle_state.csv" ]; then
  if "$root/tools/plot" "$out" >"$out/logs/plot.log" 2>&1; then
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
