"""Seeing the person and moving things (issue 12): in scenario 6 the person is seen only by the
camera-like detector and followed through the tracker, lost behind walls and reacquired; in
scenario 7 walkers cross the walk, are recorded, and a vehicle touching one is a crash; in
scenario 8 the vehicle passes a 1.3 m door without swinging from jamb to jamb. A vehicle flown
through standing walkers tells each crash naming the walker, in sim_events.csv's fields, in
metrics.json's crash events and in run.sh's summary, one line each."""
import csv
import filecmp
import os
import sys
import unittest

import harness


def csvs(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".csv"))


def sign_changes(values):
    """Sign changes of a sequence, ignoring exact zeros."""
    last, n = 0, 0
    for v in values:
        s = (v > 0) - (v < 0)
        if s == 0:
            continue
        if last and s != last:
            n += 1
        last = s
    return n


class Seeing(unittest.TestCase):
    def test_scenario6_follows_the_track_and_reacquires_after_occlusion(self):
        work = harness.scratch("s6")
        scenario = os.path.join(harness.SCENARIOS, "scenario6_occlusion.yaml")
        composed, separate = os.path.join(work, "composed"), os.path.join(work, "separate")
        harness.run(scenario, composed, "--composed", "--no-figures")
        m = harness.metrics(composed)
        t = m["tracking"]
        print("scenario 6:", {k: m[k] for k in ("distance_rms_error_m", "distance_peak_m",
                                                "min_clearance_m", "crashes")}, t)
        self.assertEqual(m["crashes"], 0)
        # The track: a few centimetres off the person while seen; the walls hide the person and
        # the track is lost, then reacquired well within a second, and never lost at the end.
        self.assertLess(t["error_rms_m"], 0.1)
        self.assertGreaterEqual(t["lost_episodes"], 1)
        self.assertLess(t["reacquire_max_s"], 1.0)
        self.assertFalse(t["lost_at_end"])
        # The failsafe acted on the track: predicting while no detection came.
        stages = harness.rows(composed, "control_status.csv")
        self.assertTrue(any(r["stage"] == "predict" and "track lost" in r["reason"]
                            for r in stages))
        # The detector publishes bearings and ranges only, at 20 Hz, measured 50 ms earlier.
        frames = harness.rows(composed, "sensors_detections.csv")
        self.assertEqual(sorted(frames[0].keys()),
                         sorted(["tick", "time_s", "measurement_time_s", "count", "azimuth_rad",
                                 "elevation_rad", "range_m", "sigma_bearing_rad",
                                 "sigma_range_m"]))
        self.assertEqual(len({r["tick"] for r in frames}), 800)
        self.assertTrue(all(int(r["tick"]) % 5 == 0 for r in frames))
        late = {round(float(r["time_s"]) - float(r["measurement_time_s"]), 9) for r in frames
                if float(r["time_s"]) >= 0.05}
        self.assertEqual(late, {0.05})
        # Deterministic across modes.
        harness.run(scenario, separate, "--no-figures")
        for f in csvs(composed):
            self.assertTrue(filecmp.cmp(os.path.join(composed, f), os.path.join(separate, f),
                                        shallow=False), "%s differs between modes" % f)

    def test_scenario7_records_the_walkers_and_calls_a_touch_a_crash(self):
        work = harness.scratch("s7")
        out = os.path.join(work, "run")
        p = harness.run(os.path.join(harness.SCENARIOS, "scenario7_crowd.yaml"), out,
                        "--composed", "--no-figures", check=False)
        self.assertIn(p.returncode, (0, 3), p.stdout + p.stderr)
        m = harness.metrics(out)
        print("scenario 7:", {k: m[k] for k in ("distance_peak_m", "min_clearance_m", "crashes",
                                                "min_walker_clearance_m")}, m["tracking"])
        walkers = harness.rows(out, "world_walkers.csv")
        self.assertEqual(len(walkers), 6 * 4000)
        # The recorder's clearance to the walkers and the dynamics' crash events agree: a
        # clearance below zero is a walker crash, and the run's exit status says so.
        touched = m["min_walker_clearance_m"] < 0.0
        walker_crashes = [c for c in m["crash_events"] if c["hit"] == "walker"]
        self.assertEqual(touched, bool(walker_crashes))
        self.assertEqual(p.returncode == 3, m["crashes"] > 0)

    def test_scenario8_passes_the_door_without_swinging(self):
        work = harness.scratch("s8")
        out = os.path.join(work, "run")
        harness.run(os.path.join(harness.SCENARIOS, "scenario8_doorway.yaml"), out,
                    "--composed", "--no-figures")
        m = harness.metrics(out)
        # In the door: the vehicle's centre within its radius of the wall (x = 8 +- 0.1 m).
        vy = [float(r["vy_mps"]) for r in harness.rows(out, "vehicle_state.csv")
              if abs(float(r["x_m"]) - 8.0) <= 0.1 + 0.35]
        print("scenario 8: lateral velocity sign changes in the door %d, peak %.3f m, "
              "clearance %.3f m" % (sign_changes(vy), m["distance_peak_m"], m["min_clearance_m"]))
        self.assertGreater(len(vy), 50)
        self.assertLessEqual(sign_changes(vy), 2)
        self.assertLessEqual(m["distance_peak_m"], 2.0)
        self.assertEqual(m["crashes"], 0)


    def test_walker_crashes_name_the_walker_everywhere(self):
        # GIVEN scenario 1's line with no avoidance and three standing walkers, taller than the
        # flight: 0 off the way, 1 and 2 on the line the vehicle follows (at 6 m and 12 m)
        work = harness.scratch("walker-crash")
        out = os.path.join(work, "run")
        walkers = "".join(
            "    - {radius: 0.3, height: 1.8, speed: 0.0, waypoints: [[%.3f, %.3f]]}\n" % (x, y)
            for x, y in ((0.0, 10.0), (5.196, 3.0), (10.392, 6.0)))
        s = harness.derived_scenario("scenario1_line", os.path.join(work, "s.yaml"), [
            ("duration_s: 30.0", "duration_s: 20.0"),
            ("services:\n", "world:\n  walkers:\n" + walkers + "\nservices:\n")])
        # WHEN it flies on through what it hits (a crash: run.sh exits 3)
        p = harness.run(s, out, "--composed", "--no-figures", "--set",
                        "vehicle.crash_ends_flight=false", check=False)
        self.assertEqual(p.returncode, 3, p.stdout + p.stderr)
        m = harness.metrics(out)
        crashes = m["crash_events"]
        print("walker crashes:", [(c["time_s"], c["hit"], c["hit_index"]) for c in crashes])
        # THEN the crashes name walkers 1 and 2, in order, from the fields
        self.assertEqual([(c["hit"], c["hit_index"]) for c in crashes],
                         [("walker", 1), ("walker", 2)])
        self.assertEqual(m["crashes"], 2)
        self.assertEqual(m["collisions"], 0)  # the static map's contacts only: there is none
        for c in crashes:
            self.assertEqual(c["vehicle_id"], 1)
            self.assertEqual(c["kind"], "crash")
            self.assertLess(c["clearance_m"], 0.0)
            self.assertGreater(c["speed_mps"], 0.1)
            self.assertAlmostEqual(c["position_m"][2], 1.5, delta=0.2)
            self.assertTrue(c["text"].startswith("walker %d at " % c["hit_index"]), c["text"])
        # AND sim_events.csv has the fields as columns, the same as metrics.json's
        with open(os.path.join(out, "sim_events.csv")) as f:
            header = f.readline().strip()
        self.assertEqual(header, "tick,time_s,kind,text,hit,hit_index,speed_mps,clearance_m,"
                                 "x_m,y_m,z_m")
        rows = [r for r in harness.rows(out, "sim_events.csv") if r["kind"] == "crash"]
        self.assertEqual([(int(r["tick"]), r["hit"], int(r["hit_index"])) for r in rows],
                         [(c["tick"], c["hit"], c["hit_index"]) for c in crashes])
        for r, c in zip(rows, crashes):
            self.assertAlmostEqual(float(r["speed_mps"]), c["speed_mps"], places=6)
            self.assertAlmostEqual(float(r["x_m"]), c["position_m"][0], places=6)
        self.assertEqual({r["hit"] for r in harness.rows(out, "sim_events.csv")
                          if r["kind"] not in ("crash", "touchdown")}, {""})
        # AND the progress line, from the run's clock as the recorder recorded it, says the end
        with open(os.path.join(out, "progress")) as f:
            self.assertTrue(f.read().startswith("sim 20 s of 20 s, tick 2000/2000, "))
        # AND run.sh's summary has one line per crash event, with its fields
        self.assertIn("run.sh: the vehicle crashed (2 crash events):", p.stderr)
        for c in crashes:
            line = "    at %.2f s: vehicle 1 crash, hit walker %d at %.2f m/s (clearance %.3f m at " % (
                c["time_s"], c["hit_index"], c["speed_mps"], c["clearance_m"])
            self.assertIn(line, p.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
