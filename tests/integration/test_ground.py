"""The ground in whole runs (lockstep): a vehicle started on its feet takes off and follows,
with no touchdown or crash; a run's metrics say its verdict, and in lockstep every tick flies
on the command of the tick before (no stale command). A scenario whose start is below the
ground is refused before any service starts."""
import os
import sys
import unittest

import harness


class Ground(unittest.TestCase):
    def test_a_vehicle_started_on_the_ground_takes_off_and_follows(self):
        work = harness.scratch("ground-start")
        out = os.path.join(work, "run")
        s = harness.derived_scenario("scenario1_line", os.path.join(work, "s.yaml"), [
            ("initial_position_m: [-2.0, 0.5, 0.2]", "initial_position_m: [-2.0, 0.5, 0.05]"),
            ("duration_s: 30.0", "duration_s: 15.0")])
        harness.run(s, out)
        m = harness.metrics(out)
        state = harness.rows(out, "vehicle_state.csv")
        events = [r["kind"] for r in harness.rows(out, "sim_events.csv")]
        print("from the ground: z0 %.3f m, z at 5 s %.3f m; RMS %.4f m; verdict %s; command gap "
              "max %.3f s; events %s" % (float(state[0]["z_m"]), float(state[500]["z_m"]),
                                         m["distance_rms_error_m"], m["verdict"],
                                         m["command_gap_max_s"], events))
        self.assertAlmostEqual(float(state[0]["z_m"]), 0.05, places=9)
        self.assertNotIn("touchdown", events)
        self.assertNotIn("crash", events)
        self.assertEqual(m["crashes"], 0)
        self.assertEqual(m["verdict"], "ok")
        self.assertLess(m["distance_rms_error_m"], 0.05)
        self.assertAlmostEqual(m["command_gap_max_s"], 0.01, places=9)
        self.assertEqual(m["stale_command_ticks"], 0)

    def test_a_start_below_the_ground_is_refused(self):
        work = harness.scratch("ground-below")
        out = os.path.join(work, "run")
        s = harness.derived_scenario("scenario1_line", os.path.join(work, "s.yaml"), [
            ("initial_position_m: [-2.0, 0.5, 0.2]", "initial_position_m: [-2.0, 0.5, 0.01]")])
        p = harness.run(s, out, check=False)
        self.assertEqual(p.returncode, 2, p.stdout + p.stderr)
        self.assertIn("vehicle.initial_position_m z = 0.01 is below the ground", p.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "logs")))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
