"""The speed modes keep the results: a composed run (every service in one process) records the
same bytes as separate processes, also with a role swapped out to its own process; a multi-rate
run (sensors and avoidance at 50 Hz, the target at 20 Hz) is deterministic, steps each service at
its own rate and still follows."""
import filecmp
import os
import sys
import unittest

import harness

SHORT = [("duration_s: 40.0", "duration_s: 12.0")]


def csvs(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".csv"))


def log(out):
    with open(os.path.join(out, "logs", "composed.log")) as f:
        return f.read()


class Modes(unittest.TestCase):
    def same(self, a, b):
        self.assertEqual(csvs(a), csvs(b))
        self.assertIn("vehicle_state.csv", csvs(a))
        for f in csvs(a):
            self.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False),
                            "%s differs between %s and %s" % (f, a, b))

    def test_composed_records_what_separate_processes_record(self):
        work = harness.scratch("composed")
        scenario = harness.derived_scenario("scenario3_heuristics",
                                            os.path.join(work, "s.yaml"), SHORT)
        separate, composed, swapped = (os.path.join(work, d) for d in ("sep", "comp", "swap"))
        harness.run(scenario, separate)
        p = harness.run(scenario, composed, "--composed")
        self.assertIn("uav_composed", p.stdout)
        harness.run(scenario, swapped, "--composed", "--swap",
                    "target=" + os.path.join(harness.BIN, "uav_target_planner"))
        self.same(separate, composed)
        self.same(separate, swapped)
        # The whole run in one process delivered its per-tick topics in-process; with a role
        # swapped out, every topic went over DDS.
        self.assertIn("go in-process", log(composed))
        self.assertIn("every topic over DDS", log(swapped))
        m = harness.metrics(composed)
        print("scenario 3, 12 s: real-time factor separate %.1f, composed %.1f" %
              (harness.metrics(separate)["real_time_factor"], m["real_time_factor"]))
        self.assertEqual(m["samples_lost_total"], 0)

    def test_multi_rate_is_deterministic_and_steps_each_service_at_its_rate(self):
        work = harness.scratch("multirate")
        rates = SHORT + [("sensors:\n", "sensors:\n  rate_hz: 50\n"),
                         ("avoidance:\n", "avoidance:\n  rate_hz: 50\n"),
                         ("target:\n", "target:\n  rate_hz: 20\n")]
        scenario = harness.derived_scenario("scenario3_heuristics",
                                            os.path.join(work, "s.yaml"), rates)
        a, b = os.path.join(work, "a"), os.path.join(work, "b")
        harness.run(scenario, a)
        harness.run(scenario, b)
        self.same(a, b)
        ticks = 1200
        self.assertEqual(len(harness.rows(a, "vehicle_state.csv")), ticks)
        self.assertEqual(len(harness.rows(a, "control_motors.csv")), ticks)
        self.assertEqual(len(harness.rows(a, "sensors_proximity.csv")), ticks // 2)
        self.assertEqual(len(harness.rows(a, "avoidance_command.csv")), ticks // 2)
        target = harness.rows(a, "target_state.csv")
        self.assertEqual(len(target), ticks // 5)
        self.assertTrue(all(int(r["tick"]) % 5 == 0 for r in target))
        m = harness.metrics(a)
        print("multi-rate scenario 3, 12 s:", {k: m[k] for k in (
            "distance_rms_error_m", "distance_peak_m", "min_clearance_m", "collisions",
            "real_time_factor")})
        # It still follows and avoids, within the bounds of the single-rate scenario 3 test.
        self.assertEqual(m["collisions"], 0)
        self.assertLessEqual(m["distance_peak_m"], 1.6)
        self.assertGreater(m["min_clearance_m"], 0.1)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
