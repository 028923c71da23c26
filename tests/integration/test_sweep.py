"""Sweeps (tools/sweep, tools/worlds): a small sweep of generated worlds x variants flies here two
at a time, resumes without flying anything again, records a failing variant without stopping,
and reports per variant; the same sweep submitted to a single-node Slurm cluster that this test
starts (munged, slurmctld, slurmd, stopped by their pids) flies as an array job and gives the
same metrics run for run (lockstep runs are deterministic)."""
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

import harness

SWEEP = os.path.join(harness.ROOT, "tools", "sweep")
WORLDS = os.path.join(harness.ROOT, "tools", "worlds")
SPEC = """name: {name}
duration_s: 10
composed: true
worlds:
  - {{family: forest, count: 1, first_seed: 1}}
  - {{family: doorways, count: 1, first_seed: 2, params: {{gap: 1.5}}}}
seeds: [5678]
variants:
  method: {{}}
  heading: {{controller.setpoint: heading}}
{extra}"""
COMPARED = ("distance_peak_m", "distance_rms_error_m", "min_clearance_m", "verdict",
            "avoid_fraction", "crashes")


def sweep(*args, env=None, timeout=900):
    return subprocess.run([SWEEP, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, timeout=timeout, env=env)


def results(out):
    r = {}
    for run in os.listdir(os.path.join(out, "runs")):
        path = os.path.join(out, "runs", run, "result.json")
        if os.path.exists(path):
            with open(path) as f:
                r[run] = json.load(f)
    return r


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A one-node Slurm cluster in a temporary directory: its own munge key and socket, its own
    ports, state and spool; SlurmUser root, no cgroups (proctrack/linuxproc, task/none)."""

    def __init__(self):
        self.dir = tempfile.mkdtemp(prefix="uav-slurm-")
        os.chmod(self.dir, 0o755)  # munged runs as user munge and must reach its directory
        self.procs = []

    def start(self):
        d = self.dir
        munge = os.path.join(d, "munge")
        os.makedirs(munge)
        os.chmod(munge, 0o755)  # munged: its socket's directory must be searchable by all
        key = os.path.join(munge, "munge.key")
        with open(key, "wb") as f:
            f.write(os.urandom(1024))
        os.chmod(key, 0o400)
        subprocess.run(["chown", "-R", "munge:munge", munge], check=True)
        self.socket = os.path.join(munge, "munge.socket")
        self.spawn("munged", ["runuser", "-u", "munge", "--", "munged", "--foreground",
                              "--socket", self.socket, "--key-file", key,
                              "--pid-file", os.path.join(munge, "munged.pid"),
                              "--log-file", os.path.join(munge, "munged.log"),
                              "--seed-file", os.path.join(munge, "munged.seed")])
        self.wait_for(lambda: os.path.exists(self.socket), "munged's socket")
        host = socket.gethostname()
        node = subprocess.run(["slurmd", "-C"], stdout=subprocess.PIPE, text=True,
                              check=True).stdout.splitlines()[0]
        cpus = [w.split("=")[1] for w in node.split() if w.startswith("CPUs=")][0]
        for sub in ("state", "spool"):
            os.makedirs(os.path.join(d, sub))
        self.conf = os.path.join(d, "slurm.conf")
        with open(self.conf, "w") as f:
            f.write("\n".join([
                "ClusterName=uavtest", "SlurmctldHost=%s(127.0.0.1)" % host, "SlurmUser=root",
                "SlurmctldPort=%d" % free_port(), "SlurmdPort=%d" % free_port(),
                "AuthType=auth/munge", "AuthInfo=socket=%s" % self.socket, "CredType=cred/munge",
                "StateSaveLocation=%s/state" % d, "SlurmdSpoolDir=%s/spool" % d,
                "SlurmctldPidFile=%s/slurmctld.pid" % d, "SlurmdPidFile=%s/slurmd.pid" % d,
                "SlurmctldLogFile=%s/slurmctld.log" % d, "SlurmdLogFile=%s/slurmd.log" % d,
                "ProctrackType=proctrack/linuxproc", "TaskPlugin=task/none",
                "SelectType=select/cons_tres", "SelectTypeParameters=CR_Core",
                "ReturnToService=2", "MpiDefault=none", "JobAcctGatherType=jobacct_gather/none",
                "AccountingStorageType=accounting_storage/none", "SchedulerType=sched/builtin",
                "NodeName=%s NodeAddr=127.0.0.1 CPUs=%s State=UNKNOWN" % (host, cpus),
                "PartitionName=uavtest Nodes=%s Default=YES MaxTime=INFINITE State=UP" % host,
                ""]))
        self.env = dict(os.environ, SLURM_CONF=self.conf)
        self.spawn("slurmctld", ["slurmctld", "-D", "-i", "-f", self.conf])
        self.spawn("slurmd", ["slurmd", "-D", "-f", self.conf])

        def idle():
            r = subprocess.run(["sinfo", "-h", "-o", "%t"], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True, env=self.env)
            return r.returncode == 0 and r.stdout.strip() in ("idle", "mix", "alloc")
        self.wait_for(idle, "an idle node in sinfo", 60)

    def spawn(self, name, cmd):
        with open(os.path.join(self.dir, name + ".out"), "w") as log:
            self.procs.append((name, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT,
                                                      env=getattr(self, "env", None))))

    def wait_for(self, ready, what, timeout=30):
        deadline = time.time() + timeout
        while not ready():
            for name, p in self.procs:
                if p.poll() is not None:
                    raise AssertionError("%s exited (%s) waiting for %s; logs in %s" % (
                        name, p.returncode, what, self.dir))
            if time.time() > deadline:
                raise AssertionError("no %s within %d s; logs in %s" % (what, timeout, self.dir))
            time.sleep(0.2)

    def logs(self):
        """The daemons' logs, for a failure's message."""
        text = []
        for root, _, files in os.walk(self.dir):
            for name in files:
                if name.endswith((".log", ".out")):
                    with open(os.path.join(root, name), errors="replace") as f:
                        text.append("--- %s\n%s" % (name, f.read()[-2000:]))
        return "\n".join(text)

    def stop(self):
        for name, p in reversed(self.procs):  # slurmd, slurmctld, munged: by their pids
            if p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=15)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        shutil.rmtree(self.dir, ignore_errors=True)


class Sweep(unittest.TestCase):
    def test_worlds_are_seeded_and_plannable(self):
        work = harness.scratch("worlds")
        a, b = os.path.join(work, "a.yaml"), os.path.join(work, "b.yaml")
        for family in ("forest", "corridor", "doorways", "clutter"):
            for path in (a, b):
                r = subprocess.run([WORLDS, family, "--seed", "7", "--out", path, "--bin",
                                    harness.BIN], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                   text=True)
                self.assertEqual(r.returncode, 0, r.stderr)
            with open(a) as fa, open(b) as fb:
                self.assertEqual(fa.read(), fb.read(), "%s: the same seed drew another world"
                                 % family)
            check = subprocess.run([os.path.join(harness.BIN, "uav_scenario"), "check", a])
            self.assertEqual(check.returncode, 0)
        r = subprocess.run([WORLDS, "doorways", "--seed", "1", "--out", a, "--param", "gap=0.2",
                            "--bin", harness.BIN], stderr=subprocess.PIPE, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("gap = 0.2 m must be in", r.stderr)

    def test_a_sweep_here_resumes_records_failures_and_reports(self):
        work = harness.scratch("sweep")
        spec = os.path.join(work, "tiny.yaml")
        with open(spec, "w") as f:
            f.write(SPEC.format(name="tiny", extra="  broken: {controller.no_such_key: 1}\n"))
        out = os.path.join(work, "out")
        t0 = time.monotonic()
        p = sweep(spec, "--out", out, "-j", "2", "--bin", harness.BIN,
                  "--domain-base", str(harness.domain() * 4 % 200 + 20))
        wall = time.monotonic() - t0
        print(p.stdout)
        print("sweep of 6 runs: %.1f s wall" % wall)
        self.assertEqual(p.returncode, 1, p.stderr)  # the broken variant failed
        r = results(out)
        self.assertEqual(len(r), 6)
        for run in r.values():
            if run["variant"] == "broken":
                self.assertEqual(run["verdict"], "failed")
                self.assertEqual(run["status"], 2)
                self.assertIn("no_such_key: unknown key", run["error"])
            else:
                self.assertIn(run["verdict"], ("ok", "crashed"))
                self.assertGreater(run["distance_peak_m"], 1.0)
        self.assertIn("6/6 runs", p.stderr)
        for f in ("summary.md", "summary.csv", "runs.csv", "boxplots.png"):
            self.assertTrue(os.path.exists(os.path.join(out, f)), f)
        with open(os.path.join(out, "summary.md")) as f:
            md = f.read()
        self.assertIn("| method | 2 |", md)
        self.assertIn("| broken | 0 | 0 | - |", md)
        # Resumed: the finished runs are kept as they are; only the failed ones fly again.
        before = {k: os.path.getmtime(os.path.join(out, "runs", k, "result.json")) for k in r}
        p = sweep(spec, "--out", out, "-j", "2", "--bin", harness.BIN,
                  "--domain-base", str(harness.domain() * 4 % 200 + 20))
        self.assertIn("6 runs, 4 done, 2 to fly", p.stdout)
        for k, t in before.items():
            changed = os.path.getmtime(os.path.join(out, "runs", k, "result.json")) != t
            self.assertEqual(changed, k.endswith("-broken"), k)
        # tools/compare reads sweeps: their per-variant summaries side by side.
        c = subprocess.run([os.path.join(harness.ROOT, "tools", "compare"), out],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(c.returncode, 0, c.stderr)
        self.assertIn("tiny/method", c.stdout)
        self.assertRegex(c.stdout, r"runs flown +2 +2 +0")

    def test_the_same_sweep_as_a_slurm_array_job(self):
        for exe in ("munged", "slurmctld", "slurmd", "sbatch", "runuser"):
            if shutil.which(exe) is None:
                self.fail("%s is not installed (deploy/install-deps.sh --tests installs "
                          "slurm-wlm and munge)" % exe)
        if os.geteuid() != 0:
            self.skipTest("the test cluster runs slurmd as root")
        work = harness.scratch("slurm")
        spec = os.path.join(work, "tiny.yaml")
        with open(spec, "w") as f:
            f.write(SPEC.format(name="tiny", extra=""))
        here, there = os.path.join(work, "here"), os.path.join(work, "slurm")
        p = sweep(spec, "--out", here, "-j", "2", "--bin", harness.BIN,
                  "--domain-base", str(harness.domain() * 4 % 200 + 20))
        self.assertEqual(p.returncode, 0, p.stderr)
        cluster = Cluster()
        try:
            try:
                cluster.start()
            except AssertionError as e:
                raise AssertionError("%s\n%s" % (e, cluster.logs()))
            t0 = time.monotonic()
            p = sweep(spec, "--out", there, "--bin", harness.BIN, "--slurm", "--partition",
                      "uavtest", "--time", "10", env=cluster.env)
            print(p.stdout)
            print("Slurm sweep of 4 runs: %.1f s wall" % (time.monotonic() - t0))
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            self.assertIn("submitted job", p.stdout)
            outs = os.listdir(os.path.join(there, "slurm"))
            self.assertEqual(len([o for o in outs if o.endswith(".out")]), 4, outs)
        finally:
            cluster.stop()
        a, b = results(here), results(there)
        self.assertEqual(sorted(a), sorted(b))
        for k in a:
            self.assertEqual({m: a[k].get(m) for m in COMPARED},
                             {m: b[k].get(m) for m in COMPARED}, k)
        self.assertTrue(os.path.exists(os.path.join(there, "summary.md")))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
