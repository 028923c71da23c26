"""Beyond ideal sensing (issue 11): scenario 5 flies on the EKF's estimate through scenario 3's
world in wind, with noisy, delayed sensors; the estimator swapped for the truth passed through
reproduces a run without an estimator byte for byte; a wrong initial guess is corrected by the
first fixes; and the sensors publish each measurement at its rate with its measurement
time."""
import filecmp
import math
import os
import sys
import unittest

import harness

SHORT = [("duration_s: 40.0", "duration_s: 12.0")]
TRUTH = [("  dynamics: uav_dynamics\n",
          "  dynamics: uav_dynamics\n  estimator: uav_estimator_truth\n")]


def csvs(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".csv"))


def rows_without(out, name, service):
    return [r for r in harness.rows(out, name) if r["service"] != service]


class Estimator(unittest.TestCase):
    def test_the_truth_passed_through_flies_as_a_run_without_an_estimator(self):
        # GIVEN scenario 3, once as it is and once with uav_estimator_truth as its estimator
        work = harness.scratch("truth")
        plain = harness.derived_scenario("scenario3_heuristics",
                                         os.path.join(work, "plain.yaml"), SHORT)
        truth = harness.derived_scenario("scenario3_heuristics",
                                         os.path.join(work, "truth.yaml"), SHORT + TRUTH)
        a, b = os.path.join(work, "plain"), os.path.join(work, "truth")
        harness.run(plain, a)
        harness.run(truth, b)
        # THEN the controller and avoidance, flying on vehicle/estimate, record the same bytes;
        # only the list of services and the acks name the estimator, and its estimate is there.
        self.assertEqual(sorted(set(csvs(b)) - set(csvs(a))), ["vehicle_estimate.csv"])
        for f in csvs(a):
            if f in ("services.csv", "sim_ack.csv"):
                continue
            self.assertTrue(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False),
                            "%s differs with the truth passed through" % f)
        self.assertEqual(rows_without(a, "sim_ack.csv", "estimator"),
                         rows_without(b, "sim_ack.csv", "estimator"))
        self.assertEqual(len(harness.rows(b, "vehicle_estimate.csv")), 1200)
        m = harness.metrics(b)
        self.assertEqual(m["estimation"]["position_max_m"], 0.0)
        self.assertIsNone(m["estimation"]["nees_mean"])  # no covariance: no consistency figure
        self.assertIsNone(harness.metrics(a)["estimation"])

    def test_scenario5_flies_on_the_estimate_in_wind_with_noisy_delayed_sensors(self):
        work = harness.scratch("s5")
        scenario = os.path.join(harness.SCENARIOS, "scenario5_realistic.yaml")
        composed, separate = os.path.join(work, "composed"), os.path.join(work, "separate")
        harness.run(scenario, composed, "--composed", "--no-figures")
        m = harness.metrics(composed)
        e = m["estimation"]
        print("scenario 5:", {k: m[k] for k in ("distance_rms_error_m", "distance_peak_m",
                                                "min_clearance_m", "crashes",
                                                "real_time_factor")}, e)
        # The targets (planner seed 5678 here; seeds 1..5 x noise 1..5 in the README).
        self.assertEqual(m["verdict"], "ok")
        self.assertEqual(m["crashes"], 0)
        self.assertLessEqual(m["distance_peak_m"], 1.8)
        self.assertGreaterEqual(m["min_clearance_m"], 0.1)
        # The estimate: within a few centimetres of the truth with 3-5 cm fixes.
        self.assertEqual(e["ticks"], 7000)  # 35 s after settling at 200 Hz
        self.assertLess(e["position_rms_m"], 0.04)
        self.assertLess(e["velocity_rms_mps"], 0.1)
        self.assertLess(e["attitude_rms_rad"], 0.05)
        # Every measurement at its rate, with its measurement time.
        self.assertEqual(len(harness.rows(composed, "sensors_imu.csv")), 8000)
        self.assertEqual(len(harness.rows(composed, "world_wind.csv")), 8000)
        self.assertEqual(len(harness.rows(composed, "sensors_altimeter.csv")), 2000)
        fixes = harness.rows(composed, "sensors_position.csv")
        self.assertEqual(len(fixes), 800)
        self.assertTrue(all(int(r["tick"]) % 10 == 0 for r in fixes))
        late = [float(r["time_s"]) - float(r["measurement_time_s"]) for r in fixes[10:]]
        self.assertTrue(all(abs(d - 0.05) < 1e-9 for d in late), late[:5])
        wind = harness.rows(composed, "world_wind.csv")
        vy = [float(r["vy_mps"]) for r in wind]
        mean = sum(vy) / len(vy)
        sd = math.sqrt(sum((x - mean) ** 2 for x in vy) / len(vy))
        self.assertAlmostEqual(float(wind[0]["mean_y_mps"]), 3.0)
        self.assertTrue(0.3 < sd < 2.0, sd)  # gusts, of sigma 1 m/s over a 40 s sample
        # Lockstep: separate processes record the same bytes as the composed process.
        harness.run(scenario, separate, "--no-figures")
        for f in csvs(composed):
            self.assertTrue(filecmp.cmp(os.path.join(composed, f), os.path.join(separate, f),
                                        shallow=False), "%s differs between modes" % f)
        # The estimate is what the controller flies on: the truth in its place flies otherwise.
        truth = harness.derived_scenario("scenario5_realistic", os.path.join(work, "t.yaml"),
                                         [("  estimator: uav_estimator\n",
                                           "  estimator: uav_estimator_truth\n")])
        t = os.path.join(work, "truth")
        harness.run(truth, t, "--composed", "--no-figures")
        self.assertFalse(filecmp.cmp(os.path.join(composed, "control_motors.csv"),
                                     os.path.join(t, "control_motors.csv"), shallow=False))

    def test_a_wrong_initial_guess_is_corrected_by_the_first_fixes(self):
        # GIVEN an initial guess 1 m off the declared start, with an uncertainty that says so
        work = harness.scratch("converge")
        scenario = harness.derived_scenario(
            "scenario5_realistic", os.path.join(work, "s.yaml"),
            [("duration_s: 40.0", "duration_s: 10.0"),
             ("estimator:\n", "estimator:\n  initial_position_error_m: [0.8, -0.6, 0.0]\n"
                               "  initial_position_sigma_m: 1.0\n")])
        out = os.path.join(work, "run")
        harness.run(scenario, out, "--composed", "--no-figures")
        truth = {r["tick"]: r for r in harness.rows(out, "vehicle_state.csv")}
        errors = []
        for r in harness.rows(out, "vehicle_estimate.csv"):
            v = truth[r["tick"]]
            errors.append((float(r["time_s"]), float(r["sigma_x_m"]), math.dist(
                [float(v[k]) for k in ("x_m", "y_m", "z_m")],
                [float(r[k]) for k in ("x_m", "y_m", "z_m")])))
        # THEN the fix of tick 0 (3-5 cm) pulls the estimate to the truth at once, the
        # uncertainty falls from 1 m to the fix's, and it stays there through the flight.
        first = errors[0][2]
        after = max(err for t, _, err in errors if t >= 1.0)
        print("error of the guess 1.0 m; of the first estimate %.3f m, largest after 1 s %.3f m"
              % (first, after))
        self.assertLess(first, 0.15)
        self.assertLess(errors[0][1], 0.05)
        self.assertLess(after, 0.1)
        self.assertEqual(harness.metrics(out)["crashes"], 0)

if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
