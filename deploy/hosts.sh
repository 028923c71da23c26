#!/usr/bin/env bash
# Hosts on one machine: network namespaces joined by veth pairs to a bridge, so the services of a
# run can be spread over "hosts" that reach each other only over UDP on their links, as separate
# machines would. deploy/run.sh --hosts uses it; it can also be used by hand (--help).
#
# Layout of a set ID (ID names the run, e.g. uav-1234-5f3a; unique, so runs at once never meet):
#   namespace ID            the bridge br0, and one veth end per host (named v-HOST)
#   namespace ID-HOST       per host: lo, and eth0 (the other veth end) with 10.77.0.N/24, N = 1,
#                           2, ... in the order the hosts are named; IPv6 off; a route for
#                           multicast (224.0.0.0/4) on eth0, so that anything sent to a group
#                           leaves on the link and is counted, never refused unseen
#   iptables, per host      rules that only count (multicast out and in, packets to the discovery
#                           server); with `loss`, rules that drop a share of what enters and
#                           leaves eth0; with `cut`, rules first in their chains that drop all of
#                           it (probability 1), which `mend` turns to probability 0, keeping
#                           their counts
# Everything lives in the namespaces of the set, so `down` removing them removes the links, the
# addresses and the rules with them.
set -euo pipefail

prog=deploy/hosts.sh
subnet=10.77.0
usage() {
  cat <<USAGE
usage: $prog COMMAND ARGUMENTS...
  up ID HOST...             make the set ID: a bridge and one namespace per HOST; prints
                            "HOST NAMESPACE ADDRESS" per host
  down ID                   stop every process left in the set's namespaces and remove them
                            (their links, addresses and rules go too)
  count-server ID PORT      count, on every host, the packets sent to the discovery server's
                            UDP port PORT (another host's address, or the loopback on its own)
  loss ID HOST P            drop a share P (0 < P < 1) of the packets entering and of those
                            leaving HOST's link (iptables statistic, at random)
  cut ID HOST [SECONDS]     cut HOST's link: drop every packet entering and leaving it (the
                            loopback is untouched), while a run goes on; with SECONDS, mend it
                            after that many seconds (0 < SECONDS <= 3600) before returning
  mend ID HOST              undo cut: HOST's link carries packets again (its loss, if any,
                            stays); the packets the cut dropped stay counted
  counters ID               one line per host: HOST NAMESPACE ADDRESS and the counts
                            multicast_out multicast_in to_server dropped_in dropped_out
                            cut_in cut_out rx_packets tx_packets (as KEY=N; dropped_*: by
                            loss, cut_*: by cut)
  exec ID HOST COMMAND...   run COMMAND in HOST's namespace
  list                      the sets on this machine (namespaces uav-A-B)
  prune                     remove the sets whose run is gone (ID uav-PID-..., PID not
                            running), e.g. after a run.sh killed with SIGKILL
  check                     exit 0 when this shell may make namespaces, else say why

  ID    uav-A-B, A and B each 1 to 16 lower-case letters or digits, e.g. uav-\$\$-\$RANDOM (run.sh
        uses uav-PID-RANDOM: its pid, so that prune knows when the run is gone)
  HOST  a lower-case letter, then up to 11 lower-case letters or digits; at most 200 hosts
Needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN: namespaces, links, iptables), iproute2 and iptables.
Addresses: $subnet.0/24 inside each set; the sets are isolated from each other and from the
machine's own network (the bridge is in a namespace of its own, with no address).
Exit status: 0; 2 for a bad argument; 4 without those capabilities or tools; else that of the
command that failed (up then removes what it made).
USAGE
}

die() { echo "hosts.sh: $*" >&2; exit 2; }

need_root() {  # the capabilities of namespaces and links, checked before anything is made
  local eff
  eff=$(sed -n 's/^CapEff:[[:space:]]*//p' /proc/self/status 2>/dev/null || true)
  [ -n "$eff" ] || eff=0
  if (( ((16#$eff >> 12) & 1) == 0 || ((16#$eff >> 21) & 1) == 0 )); then
    echo "hosts.sh: making network namespaces needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN;" \
         "this process has CapEff $eff): run as root, e.g. with sudo" >&2
    exit 4
  fi
  local tool
  for tool in ip iptables iptables-save; do
    command -v "$tool" >/dev/null 2>&1 || {
      echo "hosts.sh: no '$tool' here (deploy/install-deps.sh installs iproute2 and iptables)" >&2
      exit 4
    }
  done
}

check_id() {  # uav-A-B: two dashes, so that a host's namespace ID-HOST (three) is never a set's
  [[ "$1" =~ ^uav-[a-z0-9]{1,16}-[a-z0-9]{1,16}$ ]] ||
    die "ID '$1': use uav-A-B, A and B each 1 to 16 lower-case letters or digits"
}

check_host() {
  [[ "$1" =~ ^[a-z][a-z0-9]{0,11}$ ]] ||
    die "HOST '$1': use a lower-case letter, then up to 11 lower-case letters or digits"
}

namespaces_of() {  # ID: the bridge namespace and the host namespaces of the set that exist
  ip netns list 2>/dev/null | awk '{print $1}' | grep -E "^$1(-[a-z][a-z0-9]*)?\$" || true
}

count() {  # COMMENT SAVED: the packets of the rules of iptables-save -c output with COMMENT
  awk -v c="$1" '$0 ~ ("--comment " c "( |$)") { sub(/^\[/, ""); split($1, a, ":"); n += a[1] }
                 END { print n + 0 }' <<<"$2"
}

hosts_of() {  # ID: the hosts of the set, in the order they were made (their address order)
  local ns
  for ns in $(namespaces_of "$1"); do
    [ "$ns" = "$1" ] && continue
    printf '%s %s\n' "$(ip -n "$ns" -4 -o addr show dev eth0 2>/dev/null |
                        awk '{split($4, a, "/"); print a[1]}')" "${ns#"$1"-}"
  done | sort -t. -k4,4n | awk '{print $2}'
}

address_of() {  # ID HOST
  ip -n "$1-$2" -4 -o addr show dev eth0 2>/dev/null | awk '{split($4, a, "/"); print a[1]}'
}

ipt() {  # ID HOST iptables-args...: iptables in HOST's namespace (-w: waits for the lock)
  local ns="$1-$2"
  shift 2
  ip netns exec "$ns" iptables -w "$@"
}

down() {  # ID
  local ns pids
  for ns in $(namespaces_of "$1"); do
    # A process left in a namespace of the set is one of the set's run (started in it): stopped,
    # then removed with its namespace.
    pids=$(ip netns pids "$ns" 2>/dev/null || true)
    if [ -n "$pids" ]; then
      # shellcheck disable=SC2086
      kill -TERM $pids 2>/dev/null || true
      for _ in $(seq 1 30); do
        pids=$(ip netns pids "$ns" 2>/dev/null || true)
        [ -z "$pids" ] && break
        sleep 0.1
      done
      # shellcheck disable=SC2086
      [ -z "$pids" ] || kill -KILL $pids 2>/dev/null || true
    fi
  done
  for ns in $(namespaces_of "$1"); do
    [ "$ns" = "$1" ] && continue
    ip netns del "$ns" 2>/dev/null || echo "hosts.sh: could not remove namespace $ns" >&2
  done
  if [ -n "$(namespaces_of "$1")" ]; then
    ip netns del "$1" 2>/dev/null || echo "hosts.sh: could not remove namespace $1" >&2
  fi
  [ -z "$(namespaces_of "$1")" ]
}

up() {  # ID HOST...
  local id="$1"
  shift
  [ $# -ge 1 ] || die "up $id: name at least one HOST"
  [ $# -le 200 ] || die "up $id: $# hosts; at most 200"
  local -A seen=()
  local host
  for host in "$@"; do
    check_host "$host"
    [ -z "${seen[$host]+x}" ] || die "up $id: host '$host' named twice"
    seen[$host]=1
  done
  [ -z "$(namespaces_of "$id")" ] || die "up $id: the set exists already (namespaces" \
                                          "$(namespaces_of "$id" | tr '\n' ' ')); '$prog down $id'"
  # A failure half-way removes what was made.
  trap 'echo "hosts.sh: up $id failed; removing what was made" >&2; down "$id" || true' ERR
  ip netns add "$id"
  ip netns exec "$id" sysctl -q -w net.ipv6.conf.all.disable_ipv6=1 \
    net.ipv6.conf.default.disable_ipv6=1
  ip -n "$id" link set dev lo up
  ip -n "$id" link add name br0 type bridge
  ip -n "$id" link set dev br0 up
  local n=0 ns
  for host in "$@"; do
    n=$((n + 1)) ns="$id-$host"
    ip netns add "$ns"
    ip netns exec "$ns" sysctl -q -w net.ipv6.conf.all.disable_ipv6=1 \
      net.ipv6.conf.default.disable_ipv6=1
    ip -n "$id" link add name "v-$host" type veth peer name eth0 netns "$ns"
    ip -n "$id" link set dev "v-$host" master br0
    ip -n "$id" link set dev "v-$host" up
    ip -n "$ns" link set dev lo up
    ip -n "$ns" addr add "$subnet.$n/24" dev eth0
    ip -n "$ns" link set dev eth0 up
    ip -n "$ns" route add 224.0.0.0/4 dev eth0
    ipt "$id" "$host" -A OUTPUT -d 224.0.0.0/4 -m comment --comment uav-multicast-out
    ipt "$id" "$host" -A INPUT -d 224.0.0.0/4 -m comment --comment uav-multicast-in
    printf '%s %s %s\n' "$host" "$ns" "$subnet.$n"
  done
  trap - ERR
}

count_server() {  # ID PORT
  local host
  [[ "$2" =~ ^[0-9]{1,5}$ ]] && [ "$2" -ge 1 ] && [ "$2" -le 65535 ] ||
    die "count-server: PORT '$2' is not a UDP port"
  [ -n "$(namespaces_of "$1")" ] || die "count-server: no set $1"
  for host in $(hosts_of "$1"); do
    ipt "$1" "$host" -A OUTPUT -p udp --dport "$2" -m comment --comment uav-to-server
  done
}

loss() {  # ID HOST P
  [ -n "$(namespaces_of "$1-$2")" ] || die "loss: no host '$2' in the set $1"
  [[ "$3" =~ ^[0-9]*\.?[0-9]+$ ]] && awk -v p="$3" 'BEGIN { exit !(p > 0 && p < 1) }' ||
    die "loss $2 $3: P is a share of the packets, 0 < P < 1 (e.g. 0.1)"
  ipt "$1" "$2" -A INPUT -i eth0 -m statistic --mode random --probability "$3" \
    -m comment --comment uav-loss-in -j DROP
  ipt "$1" "$2" -A OUTPUT -o eth0 -m statistic --mode random --probability "$3" \
    -m comment --comment uav-loss-out -j DROP
}

# cut and mend: one rule per direction, first in its chain (ahead of the counting and the loss
# rules), named uav-cut-in and uav-cut-out; set_cut makes it drop with probability P (1: cut, 0:
# mended), made on the first cut and replaced after, with its counts carried over (-c).
set_cut() {  # ID HOST P
  local chain dir comment line num pkts bytes
  for dir in in out; do
    comment="uav-cut-$dir"
    if [ "$dir" = in ]; then chain=INPUT; else chain=OUTPUT; fi
    line=$(ipt "$1" "$2" -L "$chain" -n -v -x --line-numbers | grep -F "/* $comment */" || true)
    local -a rule=(-m statistic --mode random --probability "$3" -m comment --comment "$comment"
                   -j DROP)
    if [ "$dir" = in ]; then rule=(-i eth0 "${rule[@]}"); else rule=(-o eth0 "${rule[@]}"); fi
    if [ -z "$line" ]; then
      ipt "$1" "$2" -I "$chain" 1 "${rule[@]}"
    else
      read -r num pkts bytes _ <<<"$line"
      ipt "$1" "$2" -R "$chain" "$num" -c "$pkts" "$bytes" "${rule[@]}"
    fi
  done
}

cut_link() {  # ID HOST [SECONDS]
  [ -n "$(namespaces_of "$1-$2")" ] || die "cut: no host '$2' in the set $1"
  if [ $# -ge 3 ]; then
    [[ "$3" =~ ^[0-9]*\.?[0-9]+$ ]] && awk -v s="$3" 'BEGIN { exit !(s > 0 && s <= 3600) }' ||
      die "cut $2 $3: SECONDS is how long the link stays cut, 0 < SECONDS <= 3600 (e.g. 1.5)"
  fi
  set_cut "$1" "$2" 1
  if [ $# -ge 3 ]; then
    # Mended on every way out, so a cut interrupted does not outlive this command.
    trap "set_cut $1 $2 0" EXIT  # (ID and HOST are checked: no blank, no quote)
    trap 'exit 130' INT TERM
    sleep "$3"
  fi
}

mend_link() {  # ID HOST
  [ -n "$(namespaces_of "$1-$2")" ] || die "mend: no host '$2' in the set $1"
  ipt "$1" "$2" -L INPUT -n | grep -qF "/* uav-cut-in */" ||
    die "mend: the link of '$2' in the set $1 was never cut"
  set_cut "$1" "$2" 0
}

counters() {  # ID
  local host ns saved
  [ -n "$(namespaces_of "$1")" ] || die "counters: no set $1"
  for host in $(hosts_of "$1"); do
    ns="$1-$host"
    saved=$(ip netns exec "$ns" iptables-save -c -t filter)
    printf '%s %s %s multicast_out=%s multicast_in=%s to_server=%s dropped_in=%s dropped_out=%s' \
      "$host" "$ns" "$(address_of "$1" "$host")" "$(count uav-multicast-out "$saved")" \
      "$(count uav-multicast-in "$saved")" "$(count uav-to-server "$saved")" "$(count uav-loss-in "$saved")" \
      "$(count uav-loss-out "$saved")"
    printf ' cut_in=%s cut_out=%s' "$(count uav-cut-in "$saved")" "$(count uav-cut-out "$saved")"
    printf ' rx_packets=%s tx_packets=%s\n' \
      "$(ip netns exec "$ns" cat /sys/class/net/eth0/statistics/rx_packets)" \
      "$(ip netns exec "$ns" cat /sys/class/net/eth0/statistics/tx_packets)"
  done
}

list() {
  # A set is its bridge namespace, uav-A-B; its hosts are the namespaces uav-A-B-HOST.
  ip netns list 2>/dev/null | awk '{print $1}' | grep -E '^uav-[a-z0-9]+-[a-z0-9]+$' || true
}

prune() {
  local id pid
  for id in $(list); do
    pid=$(sed -n 's/^uav-\([0-9][0-9]*\)-[a-z0-9]*$/\1/p' <<<"$id")
    [ -n "$pid" ] || continue
    if ! kill -0 "$pid" 2>/dev/null; then
      echo "hosts.sh: removing $id (its run, pid $pid, is gone)"
      down "$id" || true
    fi
  done
}

[ $# -ge 1 ] || { usage >&2; exit 2; }
command="$1"
shift
case "$command" in
  -h|--help|help) usage; exit 0 ;;
  check) need_root; exit 0 ;;
esac
need_root
case "$command" in
  up) [ $# -ge 1 ] || die "up: name the ID"; check_id "$1"; up "$@" ;;
  down) [ $# -eq 1 ] || die "down ID"; check_id "$1"; down "$1" ;;
  count-server) [ $# -eq 2 ] || die "count-server ID PORT"; check_id "$1"; count_server "$@" ;;
  loss) [ $# -eq 3 ] || die "loss ID HOST P"; check_id "$1"; check_host "$2"; loss "$@" ;;
  cut) [ $# -eq 2 ] || [ $# -eq 3 ] || die "cut ID HOST [SECONDS]"; check_id "$1"; check_host "$2"
       cut_link "$@" ;;
  mend) [ $# -eq 2 ] || die "mend ID HOST"; check_id "$1"; check_host "$2"; mend_link "$@" ;;
  counters) [ $# -eq 1 ] || die "counters ID"; check_id "$1"; counters "$1" ;;
  exec)
    [ $# -ge 3 ] || die "exec ID HOST COMMAND..."
    check_id "$1"; check_host "$2"
    [ -n "$(namespaces_of "$1-$2")" ] || die "exec: no host '$2' in the set $1"
    ns="$1-$2"
    shift 2
    exec ip netns exec "$ns" "$@"
    ;;
  list) list ;;
  prune) prune ;;
  *) echo "hosts.sh: unknown command '$command'" >&2; usage >&2; exit 2 ;;
esac
