"""Scenario 1 over DDS, real processes: the drone follows the sine (and the line) target.

After settle_s = 5 s the horizontal distance to the target stays near 1.2 m
(distance_rms_error_m <= 0.10) and the altitude within 0.10 m of 1.5 m above the target."""
import os
import subprocess
import sys
import unittest

import harness


class Scenario1(unittest.TestCase):
    def fly(self, name):
        out = harness.scratch(name)
        self.out = out
        harness.run(name, out)
        m = harness.metrics(out)
        print(name, {k: m[k] for k in ("distance_mean_m", "distance_rms_error_m",
                                       "distance_peak_m", "altitude_max_error_m",
                                       "tilt_saturation_fraction", "max_tilt_rad",
                                       "real_time_factor", "steps")})
        self.assertEqual(m["steps"], 3000)
        self.assertAlmostEqual(m["sim_time_s"], 30.0, places=6)
        self.assertGreater(m["evaluated_ticks"], 2400)
        self.assertLessEqual(m["distance_rms_error_m"], 0.10)
        self.assertLessEqual(m["altitude_max_error_m"], 0.10)
        self.assertIsNone(m["min_clearance_m"])
        self.assertEqual(m["collisions"], 0)
        # Nothing lost: the recorder saw every tick (0..2999) of each topic, and the end marker.
        for topic in ("vehicle/state", "control/motors", "control/debug", "target/state"):
            self.assertEqual(m["samples_received"][topic], 3000, topic)
        self.assertEqual(m["samples_received"]["sim/clock"], 3001)
        # ... and every sample a writer counted was received (lockstep: no loss at all). A topic
        # a service declares but this run never uses (world/wind without wind) is written 0
        # times and received 0 times.
        written = {t: n for t, n in m["samples_written"].items() if n > 0}
        self.assertEqual(written, m["samples_received"])
        self.assertEqual(m["samples_written"].get("world/wind"), 0)
        self.assertEqual(m["samples_lost_total"], 0)
        # The MCAP recording reads back: every channel with an omgidl schema, the counts of
        # metrics.json, log times monotonic per channel (uav_mcap_info exits 1 otherwise).
        info = subprocess.run([os.path.join(harness.BIN, "uav_mcap_info"),
                               os.path.join(out, "run.mcap")], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
        self.assertEqual(info.returncode, 0, info.stdout)
        self.assertIn("vehicle/state [cdr, schema uav::msg::VehicleState] 3000 messages",
                      info.stdout)
        self.assertIn("control/motors [cdr, schema uav::msg::MotorCommand] 3000 messages",
                      info.stdout)
        self.assertIn("footer present", info.stdout)
        return m

    def test_sine(self):
        self.fly("scenario1_sine")

    def test_line(self):
        self.fly("scenario1_line")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
