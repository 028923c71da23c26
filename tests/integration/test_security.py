"""DDS Security (UAV_SECURITY_DIR, keys from deploy/security/make-keys.sh): a secure lockstep run
records exactly what a plain run records; during a secure realtime flight an outsider without
identity hears nothing and commands nothing, a valid identity without the permission cannot
create a control/motors writer, and the vehicle flies as usual; a tampered permissions document
stops its service. Also prints the real-time factor of a lockstep run, plain and secure."""
import contextlib
import filecmp
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import unittest

import harness

VAR = "UAV_SECURITY_DIR"
MAKE_KEYS = os.path.join(harness.ROOT, "deploy", "security", "make-keys.sh")
PROBE = os.path.join(harness.BIN, "uav_security_probe")
SHORT = [("duration_s: 30.0", "duration_s: 10.0")]
REALTIME = [("duration_s: 30.0", "duration_s: 16.0"), ("mode: lockstep", "mode: realtime")]
# Scenario 1 flies at 1.5 m; full thrust on every rotor (24 N on 1 kg) climbs far above this.
CEILING_M = 3.0
# The probe's commands carry ticks from here on: no run has that many.
PROBE_TICKS = 1000000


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


def start_probe(mode, keys=None, identity=None, seconds=4.0):
    cmd = [PROBE, "--domain", str(harness.domain()), "--mode", mode, "--seconds", str(seconds)]
    if identity:
        cmd += ["--identity", identity]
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
    m = re.search(pattern, text)
    if m is None:
        raise AssertionError("no '%s' in the probe's output:\n%s" % (pattern, text))
    return int(m.group(1))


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
        p = subprocess.run([MAKE_KEYS, cls.keys], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, timeout=120)
        if p.returncode != 0:
            raise AssertionError("make-keys.sh failed:\n" + p.stdout + p.stderr)

    def scenario(self, name, replace):
        return harness.derived_scenario("scenario1_sine", os.path.join(self.work, name), replace)

    def test_make_keys_is_idempotent_and_only_the_controller_may_command(self):
        with open(os.path.join(self.keys, "controller", "cert.pem")) as f:
            cert = f.read()
        p = subprocess.run([MAKE_KEYS, self.keys], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           text=True, timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("kept identities", p.stdout)
        with open(os.path.join(self.keys, "controller", "cert.pem")) as f:
            self.assertEqual(f.read(), cert, "a re-run replaced an existing identity")
        self.assertEqual(os.stat(os.path.join(self.keys, "ca", "ca_key.pem")).st_mode & 0o077, 0)
        roles = ["dynamics", "sensors", "target", "avoidance", "controller", "recorder", "viewer",
                 "intruder"]
        for role in roles:
            for f in ("cert.pem", "key.pem", "permissions.p7s"):
                self.assertTrue(os.path.exists(os.path.join(self.keys, role, f)), role + "/" + f)
            with open(os.path.join(self.keys, role, "permissions.xml")) as f:
                text = f.read()
            publish = re.search(r"<publish>(.*?)</publish>", text, re.S)
            may_command = publish is not None and "control/motors" in publish.group(1)
            self.assertEqual(may_command, role == "controller", role)
            self.assertNotRegex(publish.group(1) if publish else "", r"<topic>\*</topic>", role)
        usage = subprocess.run([MAKE_KEYS, "--help"], stdout=subprocess.PIPE, text=True)
        self.assertEqual(usage.returncode, 0)
        self.assertIn("usage:", usage.stdout)

    def test_a_missing_file_is_named(self):
        p = start_probe("listen", keys=self.keys, identity="nobody", seconds=0.5)
        code, out = finish(p)
        self.assertEqual(code, 1, out)
        self.assertIn(os.path.join("nobody", "cert.pem"), out)

    def test_secure_lockstep_run_records_what_a_plain_run_records(self):
        scenario = self.scenario("short.yaml", SHORT)
        plain, secure = os.path.join(self.work, "plain"), os.path.join(self.work, "secure")
        with security(None):
            harness.run(scenario, plain)
        with security(self.keys):
            harness.run(scenario, secure)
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
                         "%.2f, secure/plain %.2f\n" % (rp, rs, rs / rp))

    def test_outsiders_neither_hear_nor_command_a_secure_flight(self):
        scenario = self.scenario("realtime.yaml", REALTIME)
        out = os.path.join(self.work, "realtime-secure")
        run = start_run(scenario, out, self.keys)
        probes = []
        try:
            wait_flying(run, out)
            # Inside the 16 s flight: the outsiders and the intruder's listener at once, then the
            # intruder's writer.
            probes = [start_probe("listen"), start_probe("command"),
                      start_probe("listen", keys=self.keys, identity="intruder", seconds=6.0)]
            plain_listen, plain_listen_out = finish(probes[0])
            plain_command, plain_command_out = finish(probes[1])
            intruder_listen, intruder_listen_out = finish(probes[2])
            probes.append(start_probe("command", keys=self.keys, identity="intruder"))
            intruder_command, intruder_command_out = finish(probes[3])
            if intruder_listen == 0 and "received 0 " in intruder_listen_out:
                # Now and then the handshake of a newcomer with the dynamics does not complete
                # in time on a busy machine; a fresh participant gets a fresh handshake.
                sys.stderr.write("\nintruder heard nothing (%s); listening again\n"
                                 % intruder_listen_out.strip().splitlines()[-1])
                probes.append(start_probe("listen", keys=self.keys, identity="intruder",
                                          seconds=5.0))
                intruder_listen, intruder_listen_out = finish(probes[4])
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
