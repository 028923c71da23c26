"""A loaded machine: realtime scenario 3 while stress-ng keeps every core busy for the whole
flight. run.sh gives dynamics and the control path SCHED_FIFO (as root here), so the vehicle
neither crashes nor flips; metrics.json reports the worst gap between commands and the ticks
flown on a stale command. (UAV_SCHED=normal flies it without real-time scheduling, for
comparison: `fly(..., "normal")`.)"""
import os
import shutil
import subprocess
import sys
import unittest

import harness

DURATION_S = 30.0
MAX_TILT_RAD = 0.6  # controller.max_tilt_rad of scenario 3


def fifo_allowed():
    return shutil.which("chrt") is not None and subprocess.run(
        ["chrt", "-f", "10", "true"], stderr=subprocess.DEVNULL).returncode == 0


class Loaded(unittest.TestCase):
    def fly(self, name, sched):
        work = harness.scratch(name)
        out = os.path.join(work, "run")
        s = harness.derived_scenario("scenario3_heuristics", os.path.join(work, "s.yaml"), [
            ("mode: lockstep", "mode: realtime"),
            ("duration_s: 40.0", "duration_s: %.1f" % DURATION_S)])
        cores = os.cpu_count() or 2
        # Bounded in time: the hog ends by itself even if this test is killed.
        hog = subprocess.Popen(["stress-ng", "--cpu", str(cores), "--timeout",
                                "%ds" % int(DURATION_S + 30), "--quiet"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            env_sched = os.environ.get("UAV_SCHED")
            os.environ["UAV_SCHED"] = sched
            p = harness.run(s, out, check=False, timeout=300)
        finally:
            if env_sched is None:
                os.environ.pop("UAV_SCHED", None)
            else:
                os.environ["UAV_SCHED"] = env_sched
            hog.terminate()
            hog.wait(timeout=30)
        m = harness.metrics(out) if os.path.exists(os.path.join(out, "metrics.json")) else {}
        print("%s under %d CPU hogs: exit %d, crashes %s, max tilt %s rad, command gap max %s s, "
              "stale command ticks %s, distance peak %s m" % (
                  sched, cores, p.returncode, m.get("crashes"), m.get("max_tilt_rad"),
                  m.get("command_gap_max_s"), m.get("stale_command_ticks"),
                  m.get("distance_peak_m")))
        return p, m

    @unittest.skipUnless(shutil.which("stress-ng"), "stress-ng is not installed")
    def test_realtime_scenario3_on_a_saturated_machine(self):
        if not fifo_allowed():
            self.skipTest("SCHED_FIFO is not allowed here (needs root or CAP_SYS_NICE)")
        p, m = self.fly("loaded-fifo", "fifo")
        self.assertIn("SCHED_FIFO", p.stdout)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertEqual(m["crashes"], 0)
        self.assertEqual(m["verdict"], "ok")
        self.assertLess(m["max_tilt_rad"], MAX_TILT_RAD + 0.2)
        self.assertIsNotNone(m["command_gap_max_s"])
        self.assertIn("stale_command_ticks", m)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
