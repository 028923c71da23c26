"""The lockstep contract: two runs of the same scenario and seed record identical data (every
CSV byte for byte; only metrics.json's wall-clock fields may differ), and a --swap puts another
executable in a role."""
import filecmp
import os
import subprocess
import stat
import sys
import unittest

import harness

SHORT = [("duration_s: 30.0", "duration_s: 8.0")]


class Lockstep(unittest.TestCase):
    def test_two_runs_on_one_domain_at_once_never_mix(self):
        # GIVEN two different runs started together on the same DDS domain WHEN each has its run
        # id (its partition) THEN each records exactly what it records alone.
        work = harness.scratch("nomix")
        line = harness.derived_scenario("scenario1_line", os.path.join(work, "l.yaml"), SHORT)
        sine = harness.derived_scenario("scenario1_sine", os.path.join(work, "s.yaml"), SHORT)
        alone = {"l": os.path.join(work, "l-alone"), "s": os.path.join(work, "s-alone")}
        harness.run(line, alone["l"])
        harness.run(sine, alone["s"])
        together = {"l": os.path.join(work, "l-together"), "s": os.path.join(work, "s-together")}
        cmd = [harness.RUN_SH, "--domain", str(harness.domain()), "--bin", harness.BIN,
               "--no-build"]
        procs = [subprocess.Popen(cmd + [scenario, "--out", together[k]], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
                 for k, scenario in (("l", line), ("s", sine))]
        for p in procs:
            _, err = p.communicate(timeout=300)
            self.assertEqual(p.returncode, 0, err)
        for k in ("l", "s"):
            files = sorted(f for f in os.listdir(alone[k]) if f.endswith(".csv"))
            self.assertIn("vehicle_state.csv", files)
            for f in files:
                self.assertTrue(filecmp.cmp(os.path.join(alone[k], f),
                                            os.path.join(together[k], f), shallow=False),
                                "%s of the %s run differs when another run shares the domain" %
                                (f, k))
        m = harness.metrics(together["s"])
        self.assertEqual(m["samples_lost_total"], 0)

    def test_two_runs_record_identical_data(self):
        work = harness.scratch("determinism")
        scenario = harness.derived_scenario("scenario1_sine", os.path.join(work, "s.yaml"), SHORT)
        a, b = os.path.join(work, "a"), os.path.join(work, "b")
        harness.run(scenario, a)
        harness.run(scenario, b)
        files = sorted(f for f in os.listdir(a) if f.endswith(".csv"))
        self.assertIn("vehicle_state.csv", files)
        self.assertIn("control_motors.csv", files)
        for f in files:
            self.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False),
                            "%s differs between two lockstep runs" % f)
        ma, mb = harness.metrics(a), harness.metrics(b)
        for key in ("wall_time_s", "real_time_factor", "service_time_us_per_tick"):
            ma.pop(key), mb.pop(key)
        self.assertEqual(ma, mb)
        # A changed initial condition must change the data (the comparison can fail).
        moved = harness.derived_scenario("scenario1_sine", os.path.join(work, "m.yaml"),
                                         SHORT + [("[-2.0, 0.5, 0.2]", "[-2.0, 0.51, 0.2]")])
        c = os.path.join(work, "c")
        harness.run(moved, c)
        self.assertFalse(filecmp.cmp(os.path.join(a, "vehicle_state.csv"),
                                     os.path.join(c, "vehicle_state.csv"), shallow=False))

    def test_swap_puts_another_executable_in_a_role(self):
        work = harness.scratch("swap")
        scenario = harness.derived_scenario("scenario1_sine", os.path.join(work, "s.yaml"), SHORT)
        marker = os.path.join(work, "swapped-target-ran")
        wrapper = os.path.join(work, "my_target")
        real = os.path.join(harness.BIN, "uav_target_scripted")
        with open(wrapper, "w") as f:
            f.write("#!/bin/sh\necho \"$@\" > '%s'\nexec '%s' \"$@\"\n" % (marker, real))
        os.chmod(wrapper, os.stat(wrapper).st_mode | stat.S_IEXEC)
        out = os.path.join(work, "run")
        p = harness.run(scenario, out, "--swap", "target=" + wrapper)
        self.assertTrue(os.path.exists(marker), "the swapped executable did not run")
        self.assertIn("my_target", p.stdout)
        self.assertLessEqual(harness.metrics(out)["distance_rms_error_m"], 0.10)
        # A swap naming a role the scenario does not have is refused before anything starts.
        bad = harness.run(scenario, os.path.join(work, "bad"), "--swap", "pilot=" + wrapper,
                          check=False)
        self.assertEqual(bad.returncode, 2)
        self.assertIn("pilot", bad.stderr)
        self.assertFalse(os.path.exists(os.path.join(work, "bad", "logs")))

    def test_swap_the_target_role_from_scripted_to_planner(self):
        # Scenario 1 (line) names the scripted target; the planner plays the same role over the
        # same topics: in a run without a world it plans the line's start -> goal in free space.
        work = harness.scratch("swap-planner")
        out = os.path.join(work, "run")
        p = harness.run("scenario1_line", out, "--swap", "target=uav_target_planner")
        self.assertIn("uav_target_planner", p.stdout)
        with open(os.path.join(out, "logs", "target.log")) as f:
            self.assertIn("RRT-Connect", f.read())
        path = harness.rows(out, "target_path.csv")
        self.assertAlmostEqual(float(path[-1]["x_m"]), 20.8, places=6)  # the scenario's goal
        self.assertAlmostEqual(float(path[-1]["y_m"]), 12.0, places=6)
        m = harness.metrics(out)
        print("scenario1_line with the planner:", {k: m[k] for k in (
            "distance_rms_error_m", "distance_peak_m", "altitude_max_error_m")})
        self.assertLessEqual(m["distance_rms_error_m"], 0.10)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
