"""The launcher (tools/launch, behind deploy/run.sh) and signals, on short realtime runs:
- Ctrl-C (SIGINT to the launcher's process group, as a terminal sends it) mid-flight stops the
  run with exit status 130 and still leaves the figures and the report page of the part flown,
  and prints the summary a finished run prints (the metrics); no process of the run remains.
- A run started in the background by a shell that ignores SIGINT (`trap "" INT; run.sh ... &`)
  is not interrupted by that Ctrl-C: it flies to its end and exits 0, every service succeeding.
- SIGTERM to the launcher: exit status 130, no process of the run remains.
- SIGKILL to the launcher (it cannot clean up): no process of the run remains either (each
  service gets SIGTERM when the launcher dies).
"""
import os
import re
import signal
import subprocess
import sys
import time
import unittest

import harness

FIGURES = ("trajectory.png", "distance.png", "forces.png", "controls.png")


def scenario(work, duration_s):
    return harness.derived_scenario(
        "scenario1_sine", os.path.join(work, "s.yaml"),
        [("duration_s: 30.0", "duration_s: %.1f" % duration_s),
         ("mode: lockstep", "mode: realtime")])


def sim_time(out):
    try:
        with open(os.path.join(out, "progress")) as f:
            return float(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return -1.0


def processes_of(out):
    """The pids of every process whose command line names the run directory (the services and
    the viewer are started with --out OUT)."""
    pattern = re.sub(r"([.\[\]()*+?{}|^$\\])", r"\\\1", out)
    p = subprocess.run(["pgrep", "-f", "--", "--out %s( |$)" % pattern],
                       stdout=subprocess.PIPE, text=True)
    return [int(x) for x in p.stdout.split() if harness.alive(int(x))]


def wait_gone(out, timeout_s):
    deadline = time.time() + timeout_s
    left = processes_of(out)
    while left and time.time() < deadline:
        time.sleep(0.1)
        left = processes_of(out)
    return left


class Launcher(unittest.TestCase):
    def start(self, cmd, out):
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             start_new_session=True)
        self.addCleanup(self.kill_leftovers, p, out)
        return p

    def kill_leftovers(self, p, out):
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.communicate()
        for pid in processes_of(out):
            os.kill(pid, signal.SIGKILL)

    def wait_flying(self, p, out, t_s):
        deadline = time.time() + 60
        while sim_time(out) < t_s and time.time() < deadline and p.poll() is None:
            time.sleep(0.05)
        self.assertGreaterEqual(sim_time(out), t_s, "the run never reached t = %.1f s" % t_s)

    def run_cmd(self, s, out):
        return [harness.RUN_SH, s, "--out", out, "--domain", str(harness.domain()), "--bin",
                harness.BIN, "--no-build"]

    def test_ctrl_c_leaves_figures_report_and_summary_of_the_part_flown(self):
        work = harness.scratch("launch-int")
        out = os.path.join(work, "run")
        p = self.start(self.run_cmd(scenario(work, 30.0), out), out)
        # WHEN Ctrl-C comes 6 s into a 30 s flight (past run.settle_s, 5 s: metrics exist)
        self.wait_flying(p, out, 6.0)
        pids = processes_of(out)
        self.assertGreaterEqual(len(pids), 4, "the run's services: %s" % pids)
        os.killpg(p.pid, signal.SIGINT)
        stdout, stderr = p.communicate(timeout=60)
        print(stderr[-1500:])
        # THEN the run exits 130 (documented: interrupted), saying so and when
        self.assertEqual(p.returncode, 130, stdout + stderr)
        self.assertRegex(stderr, r"run.sh: interrupted \(SIGINT\) at sim \d")
        self.assertIn("run.sh: the run was interrupted at", stderr)
        # AND no process of the run remains
        self.assertEqual(wait_gone(out, 2.0), [], "processes left after Ctrl-C")
        for pid in pids:
            self.assertFalse(harness.alive(pid), "pid %d survived Ctrl-C" % pid)
        # AND the figures and the report page of the part flown are there
        self.assertIn("figures: %s/{" % out, stdout)
        for fig in FIGURES:
            path = os.path.join(out, fig)
            self.assertTrue(os.path.isfile(path) and os.path.getsize(path) > 1000, fig)
        self.assertIn("report: %s/report.html" % out, stdout)
        self.assertTrue(os.path.isfile(os.path.join(out, "report.html")))
        # AND the summary a finished run prints: the metrics of the part flown
        self.assertIn("metrics (%s/metrics.json):" % out, stdout)
        m = harness.metrics(out)
        self.assertGreater(m["sim_time_s"], 5.0)
        self.assertLess(m["sim_time_s"], 30.0)
        # AND no service is reported failed for having been stopped by the interrupt
        self.assertNotIn("failed with exit status", stderr)

    def test_a_background_run_whose_sigint_is_ignored_flies_to_its_end(self):
        work = harness.scratch("launch-ign")
        out = os.path.join(work, "run")
        cmd = " ".join("'%s'" % a for a in self.run_cmd(scenario(work, 10.0), out))
        # GIVEN a run started in the background by a shell that ignores SIGINT
        p = self.start(["bash", "-c", 'trap "" INT; %s & wait $!' % cmd], out)
        self.wait_flying(p, out, 2.0)
        # WHEN Ctrl-C reaches the whole process group (the shell, the launcher)
        os.killpg(p.pid, signal.SIGINT)
        stdout, stderr = p.communicate(timeout=120)
        print(stderr[-1500:])
        # THEN the run flies to its end and exits 0: no service stopped, nothing failed
        self.assertEqual(p.returncode, 0, stdout + stderr)
        self.assertNotIn("interrupted", stderr)
        self.assertNotIn("failed", stderr)
        self.assertAlmostEqual(harness.metrics(out)["sim_time_s"], 10.0, places=6)
        self.assertIn("report: %s/report.html" % out, stdout)
        self.assertEqual(wait_gone(out, 2.0), [])

    def test_sigterm_and_sigkill_of_the_launcher_leave_no_process(self):
        for sig in (signal.SIGTERM, signal.SIGKILL):
            with self.subTest(signal=sig.name):
                work = harness.scratch("launch-" + sig.name.lower())
                out = os.path.join(work, "run")
                p = self.start(self.run_cmd(scenario(work, 30.0), out), out)
                self.wait_flying(p, out, 1.0)
                pids = processes_of(out)
                self.assertGreaterEqual(len(pids), 4)
                # WHEN the launcher alone (not its group) gets the signal
                p.send_signal(sig)
                p.communicate(timeout=60)
                if sig == signal.SIGTERM:
                    self.assertEqual(p.returncode, 130)
                else:
                    self.assertEqual(p.returncode, -signal.SIGKILL)
                # THEN every process of its run ends within the services' own stop time
                left = wait_gone(out, 10.0)
                self.assertEqual(left, [], "%s left processes of the run" % sig.name)
                for pid in pids:
                    self.assertFalse(harness.alive(pid))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
