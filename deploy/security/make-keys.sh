#!/usr/bin/env bash
# Creates the DDS Security files of uav-follow with openssl only: a certificate authority, one
# identity (key + certificate) per role of a run, the signed governance document and one signed
# permissions document per identity. The services use them when UAV_SECURITY_DIR names DIR.
# Only the run's identities are made here: the tests make their own (an intruder, a foreign CA).
set -euo pipefail

# Who may publish and subscribe what: each role's declared ports (EXE --ports), so the
# permissions cannot drift from the services; every announcing service also has sim/hello. Only
# the controller publishes control/motors, and each role only its own ack topic sim/ack/ROLE, so
# no role can answer ticks in another's name. Names are fnmatch patterns in Fast DDS ('*' also
# matches '/'). The executables are found next to this script's layout (source tree: build/bin;
# build tree or install: share/uav-follow/security/../../../bin), or in $UAV_BIN.
bin="${UAV_BIN:-}"
if [ -z "$bin" ]; then
  here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
  for candidate in "$here/../../build/bin" "$here/../../../bin"; do
    if [ -x "$candidate/uav_scenario" ]; then bin=$(cd "$candidate" && pwd); break; fi
  done
fi
if [ ! -x "${bin:-.}/uav_scenario" ]; then
  echo "make-keys.sh: no uav-follow executables found (build first, or set UAV_BIN)" >&2
  exit 1
fi
# One identity per role of the registry (uav_scenario roles: name, ..., its executables), and
# the live view's.
declare -a services=()
declare -A executables=()
while IFS=$'\t' read -r role _ _ _ _ exes _; do
  services+=("$role") executables[$role]="$exes"
done < <("$bin/uav_scenario" roles)
services+=(viewer) executables[viewer]=uav_viewer
# The per-tick topics: those of the topic table that lockstep sends each tick (profile control or
# telemetry, not latched), the ones the in-process delivery of a composed run takes too.
per_tick_topics=()
while IFS=$'\t' read -r topic _ lockstep _ _ when _; do
  case "$lockstep" in control|telemetry) [ "$when" = latched ] || per_tick_topics+=("$topic") ;; esac
done < <("$bin/uav_scenario" topics)
declare -A publish=() subscribe=()
for role in "${services[@]}"; do
  pub="" sub=""
  for exe in ${executables[$role]}; do
    while read -r direction topic _; do
      case "$direction" in
        writes) pub="$pub $topic" ;;
        reads) sub="$sub $topic" ;;
      esac
      # The permissions are what keeps a role from answering as another: never grant one.
      if [ "$direction" = writes ] && [[ "$topic" == sim/ack* ]] && [ "$topic" != "sim/ack/$role" ]
      then
        echo "make-keys.sh: $exe (role $role) declares it writes $topic; a role may write only" \
          "its own ack topic sim/ack/$role" >&2
        exit 1
      fi
    done < <("$bin/$exe" --ports)
  done
  if [ "$role" != viewer ]; then pub="$pub sim/hello" sub="$sub sim/hello"; fi
  publish[$role]=$(printf '%s\n' $pub | sort -u | tr '\n' ' ')
  subscribe[$role]=$(printf '%s\n' $sub | sort -u | tr '\n' ' ')
done

domain_min=0 domain_max=232
cert_days=7300  # 20 years: the certificates should outlive any checkout of the project
not_before="2020-01-01T00:00:00" not_after="2040-01-01T00:00:00"

# What the governance protects: the domain's RTPS messages, its discovery and liveliness, and per
# topic the submessages (metadata: a DATA submessage holds its payload) and the payload alone
# (data), each NONE, SIGN (AES-GMAC authentication codes) or ENCRYPT (AES-GCM). Authentication
# (no unauthenticated participants), join access control and read and write access control on
# every topic hold at every level. --rtps, --discovery, ... override one kind of a level,
# --topic gives topics their own.
# per_tick: the metadata and data kinds of the per-tick topics, '-' for those of every topic.
declare -A preset_kinds=(
  [full]="rtps=ENCRYPT discovery=ENCRYPT liveliness=ENCRYPT metadata=ENCRYPT data=ENCRYPT per_tick=-"
  [encrypt]="rtps=NONE discovery=ENCRYPT liveliness=ENCRYPT metadata=ENCRYPT data=ENCRYPT per_tick=-"
  [sign]="rtps=NONE discovery=SIGN liveliness=SIGN metadata=SIGN data=NONE per_tick=-"
  [light]="rtps=NONE discovery=ENCRYPT liveliness=ENCRYPT metadata=ENCRYPT data=ENCRYPT
           per_tick=NONE,NONE topic:control/motors=ENCRYPT,NONE"
  [access]="rtps=NONE discovery=NONE liveliness=NONE metadata=NONE data=NONE per_tick=-"
)
presets="full encrypt sign light access"
default_protection=light

usage() {
  cat <<USAGE
usage: deploy/security/make-keys.sh [--force] [--ca-dir CADIR] [--protection LEVEL]
                                    [--rtps K] [--discovery K] [--liveliness K]
                                    [--metadata K] [--data K] [--per-tick META,DATA]
                                    [--topic PATTERN=META,DATA]... DIR

Creates in DIR (with openssl only):
  ca/identity_ca.pem, ca/permissions_ca.pem
                     the certificate of the certificate authority (EC prime256v1,
                     self-signed); one CA both authenticates identities and signs the documents
  governance.xml, governance.p7s
                     domains $domain_min-$domain_max: no unauthenticated participants, join access
                     control, every topic with read and write access control, and what
                     --protection says is signed or encrypted (default: $default_protection)
  ROLE/key.pem, ROLE/cert.pem, ROLE/permissions.xml, ROLE/permissions.p7s
                     for ROLE in: ${services[*]}
                     (subject CN=ROLE; documents signed as S/MIME by the CA; each role may
                     publish only its declared topics, of the ack topics only sim/ack/ROLE)
and the CA's private key, apart from everything a service reads:
  CADIR/ca_key.pem   mode 0600 in a directory of mode 0700; CADIR is DIR/ca-private unless
                     --ca-dir names another directory (e.g. on removable media). A service
                     reads only ca/, governance.p7s and its own ROLE/: copy those, never CADIR.

--protection LEVEL   what is signed or encrypted besides authentication and access control,
                     which every level keeps:
  full               everything encrypted: every RTPS message (rtps ENCRYPT), discovery,
                     liveliness, each topic's submessages and payload
  encrypt            discovery, liveliness, submessages and payload encrypted; the RTPS
                     message as a whole not protected (its header and the protected
                     submessages are)
  sign               discovery, liveliness and every submessage signed (data, heartbeats,
                     acknowledgements: readable on the network, not forgeable nor altered);
                     nothing encrypted, the RTPS message as a whole not protected
  light              discovery, liveliness, the hellos, acks and latched topics encrypted
                     as by encrypt, and the submessages of control/motors (the command); the
                     other per-tick topics (--per-tick) not protected: readable on the
                     network, and a sender on it that forges their submessages is not detected
  access             authentication and access control only: nothing signed or encrypted
                     beyond the authentication handshake; a participant without a valid
                     identity and permission is refused, a sniffer on the network reads all
--rtps K, --discovery K, --liveliness K, --metadata K, --data K
                     K is NONE, SIGN or ENCRYPT: overrides that one kind of the level
                     (metadata and data: of every topic without a --topic of its own); data
                     SIGN is refused: Fast DDS 2.9.1's readers cannot verify a signed payload
--per-tick META,DATA the per-tick topics (uav_scenario topics: those lockstep sends each tick,
                     profile control or telemetry) get metadata kind META and data kind DATA,
                     the others (hellos, acks, latched topics) the level's; - : the level's
--topic PATTERN=META,DATA
                     the topics PATTERN matches (a Fast DDS fnmatch pattern, '*' also
                     matches '/') get metadata kind META and data kind DATA; repeatable,
                     the first matching --topic wins, before --per-tick
The protection is kept in DIR/governance.xml: a re-run without these options keeps it, one
with them replaces all of it (a --topic or kind not given again is dropped).

Re-running keeps the CA and every identity whose key and certificate are present and verify
against the CA (missing or broken identities are made again) and re-signs every document from
the policy in this script; a lost CA certificate is made again from the CA key, a lost CA key
is an error (pass the same --ca-dir as before). A CA key that an earlier version kept in
DIR/ca/ is moved to CADIR. --force regenerates everything, the CA included.
Run the services with UAV_SECURITY_DIR=DIR (deploy/run.sh passes its environment on).
Exit status: 0 on success, 2 for a bad option, 1 if openssl fails or the CA is inconsistent.
USAGE
}

kind_of() {  # kind_of OPTION VALUE [data]: VALUE upper-cased if it is a protection kind
  local k="${2^^}"
  case "$k" in
    NONE|SIGN|ENCRYPT) ;;
    *) echo "make-keys.sh: $1 '$2': a protection kind is NONE, SIGN or ENCRYPT" >&2; return 2 ;;
  esac
  # Fast DDS 2.9.1 signs a payload without the padding it sends and its readers then drop every
  # such sample as undecodable: a run so protected never gets past tick 0.
  if [ "${3:-}" = data ] && [ "$k" = SIGN ]; then
    echo "make-keys.sh: $1 '$2': Fast DDS 2.9.1 cannot verify signed payloads (its readers drop" \
      "them: 'Error decoding encoded payload'); sign the submessages instead (metadata SIGN)," \
      "or encrypt the data" >&2
    return 2
  fi
  echo "$k"
}
force=0 dir="" ca_private="" protection="" topic_rules=()
declare -A kind_options=()
while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --force) force=1; shift ;;
    --ca-dir)
      [ $# -ge 2 ] && [ -n "$2" ] || { echo "make-keys.sh: --ca-dir needs a directory" >&2; exit 2; }
      ca_private="$2"; shift 2 ;;
    --protection)
      [ $# -ge 2 ] && [ -n "${preset_kinds[${2:-?}]:-}" ] || {
        echo "make-keys.sh: --protection '${2:-}': a level is one of: $presets" >&2; exit 2; }
      protection="$2"; shift 2 ;;
    --rtps|--discovery|--liveliness|--metadata|--data)
      [ $# -ge 2 ] || { echo "make-keys.sh: $1 needs a kind (NONE, SIGN or ENCRYPT)" >&2; exit 2; }
      kind_options[${1#--}]=$(kind_of "$1" "$2" "${1#--}") || exit 2
      shift 2 ;;
    --per-tick)
      if [ "${2:-}" = - ]; then
        kind_options[per_tick]=-
      elif [ $# -lt 2 ] || [[ ! "$2" =~ ^([^=,]+),([^=,]+)$ ]]; then
        echo "make-keys.sh: --per-tick '${2:-}': expected METADATA,DATA (e.g. NONE,ENCRYPT)" \
          "or - (as every topic)" >&2
        exit 2
      else
        meta=$(kind_of "--per-tick $2" "${BASH_REMATCH[1]}") || exit 2
        data=$(kind_of "--per-tick $2" "${BASH_REMATCH[2]}" data) || exit 2
        kind_options[per_tick]="$meta,$data"
      fi
      shift 2 ;;
    --topic)
      # PATTERN=META,DATA; the pattern holds no '=', ',', blank nor XML markup (no topic does).
      if [ $# -lt 2 ] || [[ ! "$2" =~ ^([^=,[:space:]<>&]+)=([^=,]+),([^=,]+)$ ]]; then
        echo "make-keys.sh: --topic '${2:-}': expected PATTERN=METADATA,DATA, e.g." \
          "control/motors=SIGN,ENCRYPT" >&2
        exit 2
      fi
      pattern="${BASH_REMATCH[1]}"
      meta=$(kind_of "--topic $2" "${BASH_REMATCH[2]}") || exit 2
      data=$(kind_of "--topic $2" "${BASH_REMATCH[3]}" data) || exit 2
      topic_rules+=("topic:$pattern=$meta,$data")
      shift 2 ;;
    -*) echo "make-keys.sh: unknown option $1" >&2; usage >&2; exit 2 ;;
    *) [ -z "$dir" ] || { echo "make-keys.sh: one directory only ($dir, $1)" >&2; exit 2; }
       dir="$1"; shift ;;
  esac
done
if [ -z "$dir" ]; then
  echo "make-keys.sh: a directory is required" >&2
  usage >&2
  exit 2
fi
command -v openssl >/dev/null || { echo "make-keys.sh: openssl is not installed" >&2; exit 1; }

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
[ -n "$ca_private" ] || ca_private="$dir/ca-private"
(umask 077 && mkdir -p "$ca_private")
ca_private=$(cd "$ca_private" && pwd)
# Where a service reads (DIR itself, ca/, a role's directory) is no place for the CA key.
case "$ca_private/" in
  "$dir/"|"$dir/ca/"*) bad_ca_dir=1 ;;
  *) bad_ca_dir=0
     for role in "${services[@]}"; do
       case "$ca_private/" in "$dir/$role/"*) bad_ca_dir=1 ;; esac
     done ;;
esac
if [ "$bad_ca_dir" -eq 1 ]; then
  echo "make-keys.sh: --ca-dir $ca_private is where the services read their files: keep the" \
    "CA key apart (the default is $dir/ca-private)" >&2
  exit 2
fi
chmod 700 "$ca_private"

# The protection as one line of words, level=NAME, KIND=K for the kinds, then
# topic:PATTERN=META,DATA per --topic and per topic rule of the level (the options' first, so
# they win), which governance.xml keeps so that a re-run keeps it.
# A governance of an earlier version (no such line) gets the default level.
marker="<!-- make-keys.sh protection:"
if [ -z "$protection" ] && [ "${#kind_options[@]}" -eq 0 ] && [ "${#topic_rules[@]}" -eq 0 ] &&
  [ -f "$dir/governance.xml" ] && grep -q "^$marker " "$dir/governance.xml"; then
  spec=$(sed -n "s/^$marker \(.*\) -->\$/\1/p" "$dir/governance.xml" | head -n 1)
else
  level="${protection:-$default_protection}"
  spec="level=$level" level_rules=""
  read -d '' -ra words <<<"${preset_kinds[$level]}" || true  # every line, '*' not globbed
  for pair in "${words[@]}"; do
    k="${pair%%=*}"
    case "$k" in
      topic:*) level_rules="$level_rules $pair" ;;
      *) spec="$spec $k=${kind_options[$k]:-${pair#*=}}" ;;
    esac
  done
  for rule in "${topic_rules[@]}"; do spec="$spec $rule"; done
  spec="$spec$level_rules"
fi
declare -A kinds=()
rules=()
read -ra words <<<"$spec"  # split without globbing: a topic pattern may hold '*'
for word in "${words[@]}"; do
  case "$word" in
    level=*) level="${word#level=}" ;;
    rtps=*|discovery=*|liveliness=*|metadata=*|data=*|per_tick=*)
      kinds[${word%%=*}]="${word#*=}" ;;
    topic:*=*,*)
      rules+=("${word#topic:}")
      [[ "$word" =~ =(NONE|SIGN|ENCRYPT),(NONE|ENCRYPT)$ ]] || kinds[bad]="$word" ;;
    *) kinds[bad]="$word" ;;
  esac
done
for k in rtps discovery liveliness metadata data; do
  case "$k=${kinds[$k]:-}" in data=SIGN) kinds[bad]="$k=SIGN" ;; *=NONE|*=SIGN|*=ENCRYPT) ;;
    *) kinds[bad]="$k=${kinds[$k]:-}" ;;
  esac
done
[[ "${kinds[per_tick]:-}" =~ ^(-|(NONE|SIGN|ENCRYPT),(NONE|ENCRYPT))$ ]] ||
  kinds[bad]="per_tick=${kinds[per_tick]:-}"
if [ -n "${kinds[bad]:-}" ] || [ -z "${preset_kinds[${level:-?}]:-}" ]; then
  echo "make-keys.sh: $dir/governance.xml: the protection line '$spec' is not one this script" \
    "writes ('${kinds[bad]:-level=${level:-}}'): pass --protection LEVEL to write it anew" >&2
  exit 1
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Runs openssl quietly; on failure shows what it said and stops.
ossl() {
  if ! openssl "$@" >"$work/openssl.log" 2>&1; then
    echo "make-keys.sh: openssl $1 failed:" >&2
    sed 's/^/    /' "$work/openssl.log" >&2
    exit 1
  fi
}

new_key() {  # new_key FILE: an EC prime256v1 private key, readable by its owner only
  (umask 077 && ossl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$1")
}

ca="$dir/ca"
ca_key="$ca_private/ca_key.pem" ca_cert="$ca/identity_ca.pem"
mkdir -p "$ca"
# Earlier versions kept the CA key in ca/, beside the certificate every service reads.
old_key="$ca/ca_key.pem"
if [ -e "$old_key" ]; then
  if [ "$force" -eq 1 ]; then
    rm -f "$old_key"  # everything is made new
  elif [ ! -e "$ca_key" ]; then
    mv "$old_key" "$ca_key"
    echo "make-keys.sh: moved the CA key from $old_key to $ca_key"
  elif cmp -s "$old_key" "$ca_key"; then
    rm -f "$old_key"
    echo "make-keys.sh: removed $old_key (the same key is in $ca_key)"
  else
    echo "make-keys.sh: two different CA keys, $old_key and $ca_key: keep the one that signed" \
      "$ca_cert and remove the other, or re-run with --force to make everything new" >&2
    exit 1
  fi
fi
[ ! -e "$ca_key" ] || chmod 600 "$ca_key"
if [ -d "$dir/intruder" ]; then
  echo "make-keys.sh: warning: $dir/intruder is a test identity an earlier version made; it may" \
    "read every topic: remove it" >&2
fi
# ECDSA with SHA-256: the signature algorithm the PKI-DH plugin accepts. digitalSignature: the
# CA also signs the documents, and S/MIME verification refuses a signer without it.
ca_certificate() {
  ossl req -new -x509 -sha256 -key "$ca_key" -days "$cert_days" \
    -subj "/O=uav-follow/CN=uav-follow CA" -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" -out "$ca_cert"
}
same_key() {  # same_key CERT KEY: the certificate holds the public half of the key
  [ "$(openssl x509 -in "$1" -noout -pubkey 2>/dev/null)" = \
    "$(openssl pkey -in "$2" -pubout 2>/dev/null)" ]
}
if [ "$force" -eq 1 ] || { [ ! -s "$ca_key" ] && [ ! -s "$ca_cert" ]; }; then
  force=1  # identities signed by an old CA would not verify against the new one
  new_key "$ca_key"
  ca_certificate
  echo "make-keys.sh: new CA in $ca"
elif [ ! -s "$ca_key" ]; then
  # Without its key the CA cannot sign; replacing it silently would invalidate every identity
  # made with it, here or wherever they were copied.
  echo "make-keys.sh: $ca_key is missing: restore it (or pass --ca-dir where it is), or" \
    "re-run with --force to make everything new" >&2
  exit 1
elif [ ! -s "$ca_cert" ]; then
  # Same key and subject: the identities made with the old certificate still verify.
  ca_certificate
  echo "make-keys.sh: CA certificate made again from $ca_key"
elif ! same_key "$ca_cert" "$ca_key"; then
  echo "make-keys.sh: $ca_cert is not the certificate of $ca_key (or either is unreadable):" \
    "restore them, or re-run with --force to make everything new" >&2
  exit 1
fi
cp "$ca_cert" "$ca/permissions_ca.pem"

# An identity is kept when its key matches its certificate and the certificate verifies.
identity_ok() {
  local d="$1"
  [ -s "$d/key.pem" ] && [ -s "$d/cert.pem" ] || return 1
  openssl verify -CAfile "$ca_cert" "$d/cert.pem" >/dev/null 2>&1 || return 1
  same_key "$d/cert.pem" "$d/key.pem"
}

make_identity() {
  local name="$1" d="$dir/$1"
  mkdir -p "$d"
  new_key "$d/key.pem"
  ossl req -new -sha256 -key "$d/key.pem" -subj "/CN=$name" -out "$work/$name.csr"
  printf '%s\n' "basicConstraints=critical,CA:FALSE" \
    "keyUsage=critical,digitalSignature,keyAgreement" >"$work/$name.ext"
  ossl x509 -req -sha256 -in "$work/$name.csr" -CA "$ca_cert" -CAkey "$ca_key" \
    -set_serial "0x$(openssl rand -hex 8)" -days "$cert_days" -extfile "$work/$name.ext" \
    -out "$d/cert.pem"
}

sign() {  # sign XML P7S: clear-signed S/MIME (text/plain), the form Fast DDS verifies
  # Written aside and renamed: a service starting meanwhile reads the old or the new document.
  ossl smime -sign -text -in "$1" -out "$2.new" -signer "$ca_cert" -inkey "$ca_key"
  mv "$2.new" "$2"
}

topics_xml() {  # topics_xml ELEMENT "TOPIC..."
  local element="$1" t
  local -a topics
  read -ra topics <<<"$2"  # split without globbing: '*' is a pattern for Fast DDS, not a file
  [ "${#topics[@]}" -gt 0 ] || return 0
  echo "        <$element>"
  echo "          <topics>"
  for t in "${topics[@]}"; do echo "            <topic>$t</topic>"; done
  echo "          </topics>"
  # Every run's partition (uav/RUN_ID) and the default one: the run id isolates runs, the
  # permissions decide who may write what.
  echo "          <partitions>"
  echo "            <partition>*</partition>"
  echo "          </partitions>"
  echo "        </$element>"
}

permissions_xml() {
  local name="$1"
  cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${name}_permissions">
      <subject_name>CN=$name</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>$domain_min</min><max>$domain_max</max></id_range>
        </domains>
$(topics_xml publish "${publish[$name]}")
$(topics_xml subscribe "${subscribe[$name]}")
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
}

enabled() { [ "$1" = NONE ] && echo false || echo true; }
topic_rule_xml() {  # topic_rule_xml PATTERN METADATA DATA
  cat <<XML
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>$(enabled "${kinds[discovery]}")</enable_discovery_protection>
          <enable_liveliness_protection>$(enabled "${kinds[liveliness]}")</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
XML
}
# A topic's discovery and liveliness go over the protected builtin endpoints exactly when the
# domain protects them. Fast DDS takes the first topic rule that matches: the --topic rules (the
# options', then the level's), the per-tick topics, then every topic.
{
  cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
$marker $spec -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>$domain_min</min><max>$domain_max</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>${kinds[discovery]}</discovery_protection_kind>
      <liveliness_protection_kind>${kinds[liveliness]}</liveliness_protection_kind>
      <rtps_protection_kind>${kinds[rtps]}</rtps_protection_kind>
      <topic_access_rules>
XML
  for rule in "${rules[@]}"; do
    pattern="${rule%=*}" pair="${rule##*=}"
    topic_rule_xml "$pattern" "${pair%,*}" "${pair#*,}"
  done
  if [ "${kinds[per_tick]}" != - ]; then
    for topic in "${per_tick_topics[@]}"; do
      topic_rule_xml "$topic" "${kinds[per_tick]%,*}" "${kinds[per_tick]#*,}"
    done
  fi
  topic_rule_xml '*' "${kinds[metadata]}" "${kinds[data]}"
  cat <<XML
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
} >"$dir/governance.xml"
sign "$dir/governance.xml" "$dir/governance.p7s"

made=() kept=()
for name in "${services[@]}"; do
  if [ "$force" -eq 1 ] || ! identity_ok "$dir/$name"; then
    make_identity "$name"
    made+=("$name")
  else
    kept+=("$name")
  fi
  permissions_xml "$name" | grep -v '^$' >"$dir/$name/permissions.xml"
  sign "$dir/$name/permissions.xml" "$dir/$name/permissions.p7s"
done

# Modes set explicitly, whatever the umask: what the services read (certificates, governance,
# permissions) 0644 in directories of 0755, the private keys 0600, the CA's private directory
# 0700.
chmod 755 "$dir" "$ca"
chmod 644 "$ca_cert" "$ca/permissions_ca.pem" "$dir/governance.xml" "$dir/governance.p7s"
for name in "${services[@]}"; do
  chmod 755 "$dir/$name"
  chmod 644 "$dir/$name/cert.pem" "$dir/$name/permissions.xml" "$dir/$name/permissions.p7s"
  chmod 600 "$dir/$name/key.pem"
done
chmod 700 "$ca_private"
chmod 600 "$ca_key"

[ "${#made[@]}" -eq 0 ] || echo "make-keys.sh: new identities: ${made[*]}"
[ "${#kept[@]}" -eq 0 ] || echo "make-keys.sh: kept identities: ${kept[*]}"
summary="rtps ${kinds[rtps]}, discovery ${kinds[discovery]}, liveliness ${kinds[liveliness]},"
summary="$summary metadata ${kinds[metadata]}, data ${kinds[data]}"
[ "${kinds[per_tick]}" = - ] ||
  summary="$summary; per-tick topics: metadata/data ${kinds[per_tick]}"
for rule in "${rules[@]}"; do summary="$summary; ${rule%=*}: metadata/data ${rule##*=}"; done
echo "make-keys.sh: protection $level ($summary)"
echo "make-keys.sh: governance and permissions signed in $dir (use UAV_SECURITY_DIR=$dir);" \
  "the CA key is in $ca_private: no service needs it"
