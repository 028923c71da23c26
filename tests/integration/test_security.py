"""DDS Security (UAV_SECURITY_DIR, keys from deploy/security/make-keys.sh, which makes only the
run's identities, with the CA key apart, and writes the governance of its protection level): a
secure lockstep run records exactly what a plain run records, at the default level and with
everything encrypted (--protection full); during a secure realtime flight an outsider without identity hears nothing and commands
nothing, an impostor with a controller certificate from another CA hears nothing and the services
log refusing its participant, a valid identity without the permission (the intruder, made here)
cannot create a control/motors writer, the controller's identity cannot write the sensors' ack
topic and its acks naming the sensors on its own topic are refused, and the vehicle flies as
usual (at the default level, which leaves the per-tick topics unprotected on the network:
authentication and access control alone keep these participants out); a tampered permissions
document stops its service. Also prints the real-time factor of a lockstep run, plain and secure
(the cost per level: tools/bench --security)."""
import contextlib
import filecmp
import fnmatch
import os
import xml.etree.ElementTree as ElementTree
import re
import shutil
import signal
import subprocess
import sys
import time
import unittest

import harness
import identities

VAR = "UAV_SECURITY_DIR"
MAKE_KEYS = os.path.join(harness.ROOT, "deploy", "security", "make-keys.sh")
PROBE = os.path.join(harness.BIN, "uav_security_probe")
SHORT = [("duration_s: 30.0", "duration_s: 10.0")]
REALTIME = [("duration_s: 30.0", "duration_s: 16.0"), ("mode: lockstep", "mode: realtime")]
# Scenario 1 flies at 1.5 m; full thrust on every rotor (24 N on 1 kg) climbs far above this.
CEILING_M = 3.0
# The probe's commands carry ticks from here on: no run has that many.
PROBE_TICKS = 1000000
# The identities of a run (make-keys.sh); the tests make their own beside them.
ROLES = ["dynamics", "world", "sensors", "target", "estimator", "detector", "tracker",
         "avoidance", "controller", "recorder", "viewer"]
ACKING = ["world", "sensors", "target", "estimator", "detector", "tracker", "avoidance",
          "controller", "recorder"]


@contextlib.contextmanager
def security(keys):
    """UAV_SECURITY_DIR=keys (None: unset) in the environment run.sh and the services inherit."""
    old = os.environ.get(VAR)
    if keys is None:
        os.environ.pop(VAR, None)
    else:
        os.environ[VAR] = keys
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(VAR, None)
        else:
            os.environ[VAR] = old


def probe_env(keys):
    env = dict(os.environ)
    env.pop(VAR, None)
    if keys is not None:
        env[VAR] = keys
    return env


def start_probe(mode, keys=None, identity=None, seconds=4.0, extra=()):
    cmd = [PROBE, "--domain", str(harness.domain()), "--mode", mode, "--seconds", str(seconds)]
    if identity:
        cmd += ["--identity", identity]
    cmd += list(extra)
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=probe_env(keys))


def finish(p, timeout=60):
    """Waits for a probe; returns (exit status, output). Kills it if it hangs."""
    try:
        out, _ = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, _ = p.communicate()
        raise AssertionError("the probe hung:\n" + out)
    return p.returncode, out


def count(pattern, text):
    return int(found(pattern, text))


def found(pattern, text):
    m = re.search(pattern, text)
    if m is None:
        raise AssertionError("no '%s' in the probe's output:\n%s" % (pattern, text))
    return m.group(1)


def logs(out):
    """Every log of a run directory: {name: text}."""
    d = os.path.join(out, "logs")
    texts = {}
    for name in sorted(os.listdir(d)):
        with open(os.path.join(d, name), errors="replace") as f:
            texts[name] = f.read()
    return texts


def governance(keys):
    """DIR/governance.xml: ({domain kind: value}, [(topic expression, {rule key: value})])."""
    rule = ElementTree.parse(os.path.join(keys, "governance.xml")).find(
        "domain_access_rules/domain_rule")
    domain = {e.tag: e.text for e in rule if e.tag not in ("domains", "topic_access_rules")}
    topics = [(t.findtext("topic_expression"),
               {e.tag: e.text for e in t if e.tag != "topic_expression"})
              for t in rule.find("topic_access_rules")]
    return domain, topics


def topic_kinds(topics, topic):
    """(metadata, data) kinds of the first rule matching `topic`, as Fast DDS takes them."""
    for expression, kinds in topics:
        if fnmatch.fnmatchcase(topic, expression):
            return kinds["metadata_protection_kind"], kinds["data_protection_kind"]
    raise AssertionError("no topic rule matches %s" % topic)


def run_make_keys(*args):
    return subprocess.run([MAKE_KEYS, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, timeout=120)


def start_run(scenario, out, keys):
    with security(keys):
        return subprocess.Popen([harness.RUN_SH, scenario, "--out", out, "--domain",
                                 str(harness.domain()), "--no-build"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_flying(run, out, timeout=60):
    """Waits until dynamics ticks (every service matched): the progress file appears."""
    deadline = time.time() + timeout
    while time.time() < deadline and run.poll() is None:
        if os.path.exists(os.path.join(out, "progress")):
            return
        time.sleep(0.1)
    raise AssertionError("the run never started flying (run.sh %s)" % run.poll())


def stop_run(run):
    """Ends run.sh as Ctrl-C would (it stops its services) if it is still running."""
    if run.poll() is None:
        run.send_signal(signal.SIGINT)
        try:
            run.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            run.kill()
            run.communicate()


def max_altitude(out):
    return max(float(r["z_m"]) for r in harness.rows(out, "vehicle_state.csv"))


def probe_commands_recorded(out):
    return sum(1 for r in harness.rows(out, "control_motors.csv") if int(r["tick"]) >= PROBE_TICKS)


class Security(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.environ.pop(VAR, None)  # the plain runs must be plain whatever the caller's shell has
        for f in (MAKE_KEYS, PROBE):
            if not os.access(f, os.X_OK):
                raise AssertionError("%s is missing (build the project first)" % f)
        cls.work = harness.scratch("security")
        cls.keys = os.path.join(cls.work, "keys")
        p = run_make_keys(cls.keys)
        if p.returncode != 0:
            raise AssertionError("make-keys.sh failed:\n" + p.stdout + p.stderr)
        # The test's own identities, each in a directory of its own: the intruder, a member of
        # the run (signed by its CA) that may read every topic and write none; and a controller
        # certificate from another CA, with documents that CA signed.
        cls.members = identities.member(cls.keys, os.path.join(cls.keys, "ca-private",
                                                               "ca_key.pem"),
                                        os.path.join(cls.work, "members"), "intruder")
        cls.foreign = identities.foreign(cls.keys, os.path.join(cls.work, "foreign"),
                                         "controller", publish=["control/motors", "sim/hello"])
        # The same identities with everything encrypted: a re-run re-signs the governance only.
        cls.full = os.path.join(cls.work, "keys-full")
        shutil.copytree(cls.keys, cls.full)
        p = run_make_keys("--protection", "full", cls.full)
        if p.returncode != 0:
            raise AssertionError("make-keys.sh --protection full failed:\n" + p.stdout + p.stderr)

    def scenario(self, name, replace):
        return harness.derived_scenario("scenario1_sine", os.path.join(self.work, name), replace)

    def test_make_keys_is_idempotent_and_only_the_controller_may_command(self):
        with open(os.path.join(self.keys, "controller", "cert.pem")) as f:
            cert = f.read()
        p = run_make_keys(self.keys)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("kept identities", p.stdout)
        with open(os.path.join(self.keys, "controller", "cert.pem")) as f:
            self.assertEqual(f.read(), cert, "a re-run replaced an existing identity")
        # The run's identities only; the CA key apart from what the services read, owner-only.
        self.assertEqual(sorted(d for d in os.listdir(self.keys)
                                if os.path.isdir(os.path.join(self.keys, d))),
                         sorted(ROLES + ["ca", "ca-private"]))
        self.assertEqual(sorted(os.listdir(os.path.join(self.keys, "ca"))),
                         ["identity_ca.pem", "permissions_ca.pem"])
        private = os.path.join(self.keys, "ca-private")
        self.assertEqual(os.listdir(private), ["ca_key.pem"])
        self.assertEqual(os.stat(private).st_mode & 0o777, 0o700)
        self.assertEqual(os.stat(os.path.join(private, "ca_key.pem")).st_mode & 0o777, 0o600)
        for role in ROLES:
            self.assertEqual(sorted(os.listdir(os.path.join(self.keys, role))),
                             ["cert.pem", "key.pem", "permissions.p7s", "permissions.xml"], role)
            with open(os.path.join(self.keys, role, "permissions.xml")) as f:
                text = f.read()
            publish = re.search(r"<publish>(.*?)</publish>", text, re.S)
            published = re.findall(r"<topic>(.*?)</topic>", publish.group(1)) if publish else []
            self.assertEqual("control/motors" in published, role == "controller", role)
            self.assertNotIn("*", published, role)
            # A role may answer ticks only as itself: of the ack topics, its own alone.
            self.assertEqual([t for t in published if t.startswith("sim/ack")],
                             ["sim/ack/" + role] if role in ACKING else [], role)
        usage = subprocess.run([MAKE_KEYS, "--help"], stdout=subprocess.PIPE, text=True)
        self.assertEqual(usage.returncode, 0)
        self.assertIn("usage:", usage.stdout)
        self.assertIn("--ca-dir", usage.stdout)

    def test_make_keys_writes_the_protection_of_its_level(self):
        per_tick = [line.split("\t")[0] for line in subprocess.run(
            [os.path.join(harness.BIN, "uav_scenario"), "topics"], check=True,
            stdout=subprocess.PIPE, text=True).stdout.splitlines()
            if line.split("\t")[2] in ("control", "telemetry") and
            line.split("\t")[5] != "latched"]
        self.assertIn("vehicle/state", per_tick)
        self.assertNotIn("sim/end", per_tick)
        lifecycle = ["sim/hello", "sim/ack/controller", "sim/end", "world/octomap", "target/path"]
        for keys, level in ((self.keys, "light"), (self.full, "full")):
            domain, topics = governance(keys)
            # Every level keeps authentication and access control.
            self.assertEqual(domain["allow_unauthenticated_participants"], "false", level)
            self.assertEqual(domain["enable_join_access_control"], "true", level)
            for expression, kinds in topics:
                self.assertEqual(kinds["enable_read_access_control"], "true", expression)
                self.assertEqual(kinds["enable_write_access_control"], "true", expression)
            self.assertEqual(domain["discovery_protection_kind"], "ENCRYPT", level)
            self.assertEqual(domain["liveliness_protection_kind"], "ENCRYPT", level)
            # The governance that is signed is the one written.
            with open(os.path.join(keys, "governance.p7s")) as f:
                self.assertIn("level=%s " % level, f.read())
        # The default (light): the per-tick topics open but for the command's submessages, the
        # lifecycle (hellos, acks, latched topics) encrypted.
        domain, topics = governance(self.keys)
        self.assertEqual(domain["rtps_protection_kind"], "NONE")
        for topic in per_tick:
            self.assertEqual(topic_kinds(topics, topic),
                             ("ENCRYPT" if topic == "control/motors" else "NONE", "NONE"), topic)
        for topic in lifecycle:
            self.assertEqual(topic_kinds(topics, topic), ("ENCRYPT", "ENCRYPT"), topic)
        # full: everything encrypted, and a re-run without options keeps it.
        p = run_make_keys(self.full)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("protection full (rtps ENCRYPT", p.stdout)
        domain, topics = governance(self.full)
        self.assertEqual(domain["rtps_protection_kind"], "ENCRYPT")
        for topic in per_tick + lifecycle:
            self.assertEqual(topic_kinds(topics, topic), ("ENCRYPT", "ENCRYPT"), topic)
        # A governance of an earlier version (no protection line) gets the default level.
        old = os.path.join(self.work, "keys-earlier")
        shutil.copytree(self.full, old)
        with open(os.path.join(old, "governance.xml")) as f:
            lines = [line for line in f if "make-keys.sh protection:" not in line]
        with open(os.path.join(old, "governance.xml"), "w") as f:
            f.writelines(lines)
        p = run_make_keys(old)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("protection light (rtps NONE", p.stdout)
        # access: nothing protected beyond authentication and access control.
        access = os.path.join(self.work, "keys-access")
        shutil.copytree(self.keys, access)
        p = run_make_keys("--protection", "access", access)
        self.assertEqual(p.returncode, 0, p.stderr)
        domain, topics = governance(access)
        self.assertEqual([domain[k] for k in ("rtps_protection_kind", "discovery_protection_kind",
                                              "liveliness_protection_kind")], ["NONE"] * 3)
        self.assertEqual(domain["allow_unauthenticated_participants"], "false")
        for topic in per_tick + lifecycle:
            self.assertEqual(topic_kinds(topics, topic), ("NONE", "NONE"), topic)
        # Signed payloads (data SIGN) are refused: Fast DDS 2.9.1's readers drop them.
        with open(os.path.join(access, "governance.xml")) as f:
            before = f.read()
        for args in (["--data", "SIGN"], ["--per-tick", "NONE,SIGN"],
                     ["--topic", "control/motors=NONE,SIGN"], ["--protection", "none"],
                     ["--rtps", "maybe"]):
            p = run_make_keys(*args, access)
            self.assertEqual(p.returncode, 2, args)
            self.assertIn("make-keys.sh: " + args[0], p.stderr)
        with open(os.path.join(access, "governance.xml")) as f:
            self.assertEqual(f.read(), before, "a refused option changed the governance")

    def test_make_keys_sets_its_modes_whatever_the_umask(self):
        # GIVEN a umask that would leave every file writable by all
        keys = os.path.join(self.work, "keys-umask")
        old = os.umask(0)
        try:
            p = run_make_keys(keys)
        finally:
            os.umask(old)
        self.assertEqual(p.returncode, 0, p.stderr)
        # THEN certificates, governance and permissions are 0644 in 0755 directories, the
        # private keys 0600 and the CA's private directory 0700
        def mode(*path):
            return os.stat(os.path.join(keys, *path)).st_mode & 0o777
        self.assertEqual(mode(), 0o755)
        self.assertEqual(mode("ca"), 0o755)
        self.assertEqual(mode("ca", "identity_ca.pem"), 0o644)
        self.assertEqual(mode("governance.p7s"), 0o644)
        self.assertEqual(mode("ca-private"), 0o700)
        self.assertEqual(mode("ca-private", "ca_key.pem"), 0o600)
        roles = [r for r in os.listdir(keys) if os.path.isfile(os.path.join(keys, r, "key.pem"))]
        self.assertGreaterEqual(len(roles), 5)
        for role in roles:
            self.assertEqual(mode(role), 0o755, role)
            self.assertEqual(mode(role, "key.pem"), 0o600, role)
            self.assertEqual(mode(role, "cert.pem"), 0o644, role)
            self.assertEqual(mode(role, "permissions.p7s"), 0o644, role)
        for top, dirs, files in os.walk(keys):
            for f in dirs + files:
                self.assertFalse(os.stat(os.path.join(top, f)).st_mode & 0o002,
                                 "%s is writable by all" % os.path.join(top, f))

    def test_make_keys_keeps_the_ca_key_where_it_is_told(self):
        # GIVEN --ca-dir: no CA key anywhere under the services' directory
        keys, offline = os.path.join(self.work, "keys-apart"), os.path.join(self.work, "offline")
        p = run_make_keys("--ca-dir", offline, keys)
        self.assertEqual(p.returncode, 0, p.stderr)
        for top, _, files in os.walk(keys):
            self.assertNotIn("ca_key.pem", files, top)
        self.assertEqual(os.stat(offline).st_mode & 0o777, 0o700)
        self.assertEqual(os.stat(os.path.join(offline, "ca_key.pem")).st_mode & 0o777, 0o600)
        # WHEN it is re-run without it THEN the missing key is named, nothing is replaced
        with open(os.path.join(keys, "ca", "identity_ca.pem")) as f:
            ca = f.read()
        p = run_make_keys(keys)
        self.assertEqual(p.returncode, 1, p.stdout)
        self.assertIn("ca_key.pem is missing", p.stderr)
        self.assertIn("--ca-dir", p.stderr)
        p = run_make_keys("--ca-dir", offline, keys)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("kept identities", p.stdout)
        with open(os.path.join(keys, "ca", "identity_ca.pem")) as f:
            self.assertEqual(f.read(), ca)
        # A directory a service reads is refused for the CA key.
        p = run_make_keys("--ca-dir", os.path.join(keys, "controller"), keys)
        self.assertEqual(p.returncode, 2, p.stdout)
        # AND a key directory of an earlier version (the CA key in ca/) has its key moved apart
        old = os.path.join(self.work, "keys-old")
        shutil.copytree(self.keys, old)
        os.rename(os.path.join(old, "ca-private", "ca_key.pem"),
                  os.path.join(old, "ca", "ca_key.pem"))
        os.rmdir(os.path.join(old, "ca-private"))
        p = run_make_keys(old)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("moved the CA key", p.stdout)
        self.assertIn("kept identities", p.stdout)
        self.assertFalse(os.path.exists(os.path.join(old, "ca", "ca_key.pem")))
        self.assertEqual(os.stat(os.path.join(old, "ca-private")).st_mode & 0o777, 0o700)

    def test_a_missing_file_is_named(self):
        p = start_probe("listen", keys=self.keys, identity="nobody", seconds=0.5)
        code, out = finish(p)
        self.assertEqual(code, 1, out)
        self.assertIn(os.path.join("nobody", "cert.pem"), out)

    def test_secure_lockstep_run_records_what_a_plain_run_records(self):
        scenario = self.scenario("short.yaml", SHORT)
        plain = os.path.join(self.work, "plain")
        with security(None):
            harness.run(scenario, plain)
        # The default level, then everything encrypted.
        for keys, level in ((self.keys, "light"), (self.full, "full")):
            with self.subTest(level=level):
                secure = os.path.join(self.work, "secure-" + level)
                with security(keys):
                    harness.run(scenario, secure)
                self.assert_same_records(plain, secure, level)

    def assert_same_records(self, plain, secure, level):
        mp, ms = harness.metrics(plain), harness.metrics(secure)
        for key in ("distance_rms_error_m", "distance_peak_m", "steps"):
            self.assertEqual(mp[key], ms[key], key)
        files = sorted(f for f in os.listdir(plain) if f.endswith(".csv"))
        self.assertIn("vehicle_state.csv", files)
        self.assertEqual(files, sorted(f for f in os.listdir(secure) if f.endswith(".csv")))
        for f in files:
            if f == "sim_ack.csv":
                # The readiness answers (tick -1) reach the recorder only if its volatile sim/ack
                # reader matched the writer before the answer was written: discovery timing,
                # slower with the security handshake. Every tick of the run must be the same.
                ticks = [[r for r in harness.rows(d, f) if r["tick"] != "-1"]
                         for d in (plain, secure)]
                self.assertEqual(ticks[0], ticks[1], "sim_ack.csv differs between plain and secure")
                continue
            self.assertTrue(filecmp.cmp(os.path.join(plain, f), os.path.join(secure, f),
                                        shallow=False), "%s differs between plain and secure" % f)
        rp, rs = mp["real_time_factor"], ms["real_time_factor"]
        sys.stderr.write("\nreal-time factor, lockstep scenario1_sine 10 s: plain %.2f, secure "
                         "(%s) %.2f, secure/plain %.2f\n" % (rp, level, rs, rs / rp))

    def test_outsiders_neither_hear_nor_command_a_secure_flight(self):
        scenario = self.scenario("realtime.yaml", REALTIME)
        out = os.path.join(self.work, "realtime-secure")
        run = start_run(scenario, out, self.keys)
        probes = []
        try:
            wait_flying(run, out)
            # Inside the 16 s flight: the outsiders and the intruder's listener at once; then the
            # intruder's writer, the impostor, and the controller's identity answering as the
            # sensors, on their topic and on its own.
            probes = [start_probe("listen"), start_probe("command"),
                      start_probe("listen", keys=self.members, identity="intruder", seconds=6.0)]
            plain_listen, plain_listen_out = finish(probes[0])
            plain_command, plain_command_out = finish(probes[1])
            intruder_listen, intruder_listen_out = finish(probes[2])
            later = {
                "intruder_command": start_probe("command", keys=self.members,
                                                identity="intruder"),
                "impostor": start_probe("listen", keys=self.foreign, identity="controller"),
                "ack_theirs": start_probe("ack", keys=self.keys, identity="controller",
                                          seconds=1.0, extra=["--as", "sensors"]),
                "ack_own": start_probe("ack", keys=self.keys, identity="controller",
                                       extra=["--as", "sensors", "--on", "controller"]),
            }
            if intruder_listen == 0 and "received 0 " in intruder_listen_out:
                # Now and then the handshake of a newcomer with the dynamics does not complete
                # in time on a busy machine; a fresh participant gets a fresh handshake.
                sys.stderr.write("\nintruder heard nothing (%s); listening again\n"
                                 % intruder_listen_out.strip().splitlines()[-1])
                later["intruder_listen"] = start_probe("listen", keys=self.members,
                                                       identity="intruder", seconds=5.0)
            probes += list(later.values())
            result = {name: finish(p) for name, p in later.items()}
            intruder_command, intruder_command_out = result["intruder_command"]
            if "intruder_listen" in result:
                intruder_listen, intruder_listen_out = result["intruder_listen"]
            stdout, stderr = run.communicate(timeout=120)
        finally:
            for p in probes:
                if p.poll() is None:
                    p.kill()
                    p.communicate()
            stop_run(run)
        self.assertEqual(run.returncode, 0, stdout + stderr)
        # (a) Without identity: authentication never completes, so nothing matches.
        self.assertEqual(plain_listen, 0, plain_listen_out)
        self.assertEqual(count(r"received (\d+) vehicle/state", plain_listen_out), 0)
        self.assertEqual(plain_command, 0, plain_command_out)
        self.assertGreater(count(r"wrote (\d+) control/motors", plain_command_out), 0)
        self.assertEqual(count(r"matched (\d+) readers", plain_command_out), 0)
        # (b) A valid identity may read (so the flight was on the air) but not command.
        self.assertEqual(intruder_listen, 0, intruder_listen_out)
        self.assertGreater(count(r"received (\d+) vehicle/state", intruder_listen_out), 0,
                           intruder_listen_out)
        self.assertEqual(intruder_command, 3, intruder_command_out)
        self.assertIn("writer refused", intruder_command_out)
        # (c) A controller certificate from another CA: refused at authentication, so it hears
        # nothing, and the services say so in their logs, naming its participant.
        impostor, impostor_out = result["impostor"]
        self.assertEqual(impostor, 0, impostor_out)
        self.assertEqual(count(r"received (\d+) vehicle/state", impostor_out), 0)
        self.assertEqual(count(r"matched (\d+) writers", impostor_out), 0)
        guid = found(r"participant (\S+)", impostor_out)
        texts = logs(out)
        naming = [name for name, text in texts.items()
                  if "DDS Security: refused participant " + guid in text]
        self.assertTrue(naming, "no log of %s names the refused participant %s:\n%s" % (
            out, guid, "\n".join("--- %s\n%s" % kv for kv in texts.items())))
        # (d) The controller's identity answers only as itself: the sensors' ack topic is not
        # its to write, and its acks naming the sensors on its own topic are refused by the
        # dynamics (and the recorder), so they never count.
        ack_theirs, ack_theirs_out = result["ack_theirs"]
        self.assertEqual(ack_theirs, 3, ack_theirs_out)
        self.assertIn("writer refused: controller cannot create a writer on sim/ack/sensors",
                      ack_theirs_out)
        ack_own, ack_own_out = result["ack_own"]
        self.assertEqual(ack_own, 0, ack_own_out)
        self.assertGreater(count(r"matched (\d+) readers", ack_own_out), 0, ack_own_out)
        self.assertRegex(texts["dynamics.log"], r"dynamics: refused \d+ sample\(s\) on "
                         r"sim/ack/controller: an ack naming 'sensors'")
        self.assertEqual([r for r in harness.rows(out, "sim_ack.csv")
                          if int(r["tick"]) >= PROBE_TICKS], [])
        # The flight itself is untouched.
        self.assertEqual(probe_commands_recorded(out), 0)
        self.assertLess(max_altitude(out), CEILING_M)
        m = harness.metrics(out)
        self.assertEqual(m["steps"], 1600)
        self.assertLessEqual(m["distance_rms_error_m"], 0.10)

    def test_the_same_outsider_takes_over_a_plain_flight(self):
        # The comparison of the secure flight can fail: without security the probe's full thrust
        # reaches the dynamics and the vehicle climbs away.
        scenario = self.scenario("realtime.yaml", REALTIME)
        out = os.path.join(self.work, "realtime-plain")
        run = start_run(scenario, out, None)
        probes = []
        try:
            wait_flying(run, out)
            probes = [start_probe("command"), start_probe("listen")]
            code, probe_out = finish(probes[0])
            listen_code, listen_out = finish(probes[1])
            run.communicate(timeout=120)
        finally:
            for p in probes:
                if p.poll() is None:
                    p.kill()
                    p.communicate()
            stop_run(run)
        self.assertEqual(code, 0, probe_out)
        self.assertGreater(count(r"matched (\d+) readers", probe_out), 0)
        self.assertEqual(listen_code, 0, listen_out)
        self.assertGreater(count(r"received (\d+) vehicle/state", listen_out), 0)
        self.assertGreater(probe_commands_recorded(out), 0)
        self.assertGreater(max_altitude(out), CEILING_M)

    def test_tampered_permissions_stop_the_controller(self):
        keys = os.path.join(self.work, "tampered")
        shutil.copytree(self.keys, keys)
        path = os.path.join(keys, "controller", "permissions.p7s")
        with open(path, "rb") as f:
            data = bytearray(f.read())
        # One bit of the signed text: the grant's name, so the XML stays valid and only the
        # signature can tell.
        at = data.index(b'<grant name="controller') + len(b'<grant name="')
        data[at] ^= 0x01
        with open(path, "wb") as f:
            f.write(data)
        out = os.path.join(self.work, "tampered-run")
        with security(keys):
            p = harness.run(self.scenario("short.yaml", SHORT), out, check=False, timeout=180)
        self.assertNotEqual(p.returncode, 0, p.stdout)
        self.assertIn("controller", p.stderr)
        with open(os.path.join(out, "logs", "controller.log")) as f:
            log = f.read()
        self.assertIn("cannot create a DDS participant", log)
        self.assertIn("DDS Security refused the identity or permissions", log)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
