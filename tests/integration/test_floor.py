"""The floor is the run: uav_floor calls the same step function of every role as the services do,
so it records the same vehicle/state as a lockstep run, byte for byte. Scenario 3 (the heuristics:
sensors, target, avoidance, controller), 5 (the estimator on a 200 Hz IMU, roles at 100 Hz, the
plant's aerodynamics and wind) and 7 (walkers the beams meet with their velocity, the detector and
the tracker), each shortened to 15 s; the floor flies the run's own scenario.yaml."""
import os
import subprocess
import sys
import unittest

import harness

SCENARIOS = ["scenario3_heuristics", "scenario5_realistic", "scenario7_crowd"]
DURATION_S = "15"


def first_difference(a, b):
    """(line number, line of a, line of b) of the first line that differs, or None."""
    with open(a) as fa, open(b) as fb:
        la, lb = fa.read().splitlines(), fb.read().splitlines()
    for i in range(max(len(la), len(lb))):
        x = la[i] if i < len(la) else "<none>"
        y = lb[i] if i < len(lb) else "<none>"
        if x != y:
            return i + 1, x, y
    return None


class Floor(unittest.TestCase):
    def check(self, name):
        work = harness.scratch("floor-" + name)
        run = os.path.join(work, "run")
        harness.run(name, run, "--composed", "--no-figures", "--duration", DURATION_S)
        recorded = os.path.join(run, "vehicle_state.csv")
        floor = os.path.join(work, "floor_vehicle_state.csv")
        p = subprocess.run([os.path.join(harness.BIN, "uav_floor"),
                            os.path.join(run, "scenario.yaml"), "--runs", "1",
                            "--vehicle-state", floor],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=600)
        self.assertEqual(p.returncode, 0, p.stderr)
        print("%s, %s s:\n%s" % (name, DURATION_S, p.stdout.rstrip()))
        with open(recorded) as f:
            rows = sum(1 for _ in f) - 1
        # 15 s of ticks at the scenario's rate, every one recorded.
        self.assertGreaterEqual(rows, 1500)
        self.assertEqual(first_difference(recorded, floor), None,
                         "%s: the floor's vehicle_state.csv differs from the recorder's (line, "
                         "recorder, floor)" % name)
        with open(recorded, "rb") as fa, open(floor, "rb") as fb:
            self.assertEqual(fa.read(), fb.read())

    def test_scenario3_floor_records_the_run(self):
        self.check("scenario3_heuristics")

    def test_scenario5_floor_records_the_run(self):
        self.check("scenario5_realistic")

    def test_scenario7_floor_records_the_run(self):
        self.check("scenario7_crowd")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
