"""Scenario 1 over DDS, real processes: the drone follows the sine (and the line) target.

After settle_s = 5 s the horizontal distance to the target stays near 1.2 m
(distance_rms_error_m <= 0.10) and the altitude within 0.10 m of 1.5 m above the target."""
import sys
import unittest

import harness


class Scenario1(unittest.TestCase):
    def fly(self, name):
        out = harness.scratch(name)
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
        # ... and every sample a writer counted was received (lockstep: no loss at all).
        self.assertEqual(m["samples_written"], m["samples_received"])
        self.assertEqual(m["samples_lost_total"], 0)
        return m

    def test_sine(self):
        self.fly("scenario1_sine")

    def test_line(self):
        self.fly("scenario1_line")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
