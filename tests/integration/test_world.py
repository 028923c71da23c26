"""The world on the wire (issue 22): the world role publishes the map and the walkers of each
tick, and every consumer takes them from there. Swapping in another walker mover,
uav_world_shadow (the scenario's world and, from half the run on, one walker more standing on the
vehicle), must change what the beams, the detector and the dynamics' crash check see, from the
tick the walker appears and not before: they see the world role's walkers, not the scenario's."""
import os
import sys
import unittest

import harness

DURATION_S = 12.0
RATE_HZ = 100
ONSET_TICK = 600  # world::shadow_start_s: half the run (after settle_s = 5 s)
SELF_RADIUS_M = 0.35  # scenario 6's sensors.self_radius: where a beam from inside a walker hits
BEAMS = ("n", "s", "e", "w", "ne", "nw", "se", "sw")


def by_tick(rows):
    out = {}
    for r in rows:
        out.setdefault(int(r["tick"]), []).append(r)
    return out


class World(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # GIVEN scenario 6 (walls, boxes, the detector and tracker; no walkers), 12 s, without
        # false detections (so a frame with a detection saw the person), flown twice: with the
        # scenario's world (uav_world, implied by its obstacles) and with uav_world_shadow
        work = harness.scratch("world")
        cls.work = work
        common = [("duration_s: 40.0", "duration_s: %.1f" % DURATION_S)]
        plain = harness.derived_scenario("scenario6_occlusion", os.path.join(work, "plain.yaml"),
                                         common)
        shadow = harness.derived_scenario(
            "scenario6_occlusion", os.path.join(work, "shadow.yaml"),
            common + [("  dynamics: uav_dynamics\n",
                       "  dynamics: uav_dynamics\n  world: uav_world_shadow\n")])
        sets = ["--set", "detector.false_detections=0"]
        cls.plain = os.path.join(work, "plain")
        cls.shadow = os.path.join(work, "shadow")
        harness.run(plain, cls.plain, "--composed", "--no-figures", *sets)
        # WHEN the shadow world plays the role (the vehicle crashes into its walker: exit 3)
        cls.shadow_run = harness.run(shadow, cls.shadow, "--composed", "--no-figures", *sets,
                                     check=False)
        cls.separate = os.path.join(work, "shadow-separate")
        cls.separate_run = harness.run(shadow, cls.separate, "--no-figures", *sets, check=False)

    def test_the_run_names_the_world_role_that_played(self):
        self.assertEqual(self.shadow_run.returncode, 3,
                         self.shadow_run.stdout + self.shadow_run.stderr)
        played = {r["service"]: r["executable"] for r in harness.rows(self.shadow, "services.csv")}
        self.assertEqual(played["world"], "uav_world_shadow")
        plain = {r["service"]: r["executable"] for r in harness.rows(self.plain, "services.csv")}
        self.assertEqual(plain["world"], "uav_world")
        # The map is the world role's in both: the same bytes.
        with open(os.path.join(self.plain, "world_octomap.bt"), "rb") as a, \
                open(os.path.join(self.shadow, "world_octomap.bt"), "rb") as b:
            self.assertEqual(a.read(), b.read())

    def test_until_the_walker_appears_the_runs_are_the_same(self):
        # THEN before the onset tick every vehicle state and every beam is the same bits: the
        # shadow world is the scenario's until then, and nothing else differs
        for name in ("vehicle_state.csv", "sensors_proximity.csv", "sensors_detections.csv"):
            a = [r for r in harness.rows(self.plain, name) if int(r["tick"]) < ONSET_TICK]
            b = [r for r in harness.rows(self.shadow, name) if int(r["tick"]) < ONSET_TICK]
            self.assertGreater(len(a), 0)
            self.assertEqual(a, b, name)
        # AND after it the flight differs (the beams pushed it): the walker was felt
        a = [r for r in harness.rows(self.plain, "vehicle_state.csv")]
        b = [r for r in harness.rows(self.shadow, "vehicle_state.csv")]
        self.assertNotEqual(a[-1], b[-1])

    def test_the_recorded_walkers_are_the_world_roles(self):
        walkers = by_tick(harness.rows(self.shadow, "world_walkers.csv"))
        states = by_tick(harness.rows(self.shadow, "vehicle_state.csv"))
        # THEN world_walkers.csv has the one walker from the onset on, on the vehicle of the tick
        self.assertEqual(min(walkers), ONSET_TICK)
        self.assertEqual(len(walkers), DURATION_S * RATE_HZ - ONSET_TICK)
        for k in (ONSET_TICK, ONSET_TICK + 1, ONSET_TICK + 250):
            (w,) = walkers[k]
            (v,) = states[k]
            self.assertEqual(int(w["walker"]), 0)
            self.assertEqual(float(w["x_m"]), float(v["x_m"]))
            self.assertEqual(float(w["y_m"]), float(v["y_m"]))
            self.assertEqual(float(w["radius_m"]), 0.6)
        # AND the scenario's world has no walkers: the plain run records none
        self.assertFalse(os.path.exists(os.path.join(self.plain, "world_walkers.csv")))

    def test_the_beams_see_the_walker_from_its_first_tick(self):
        beams = by_tick(harness.rows(self.shadow, "sensors_proximity.csv"))
        plain = by_tick(harness.rows(self.plain, "sensors_proximity.csv"))
        # THEN from the onset tick on (kCurrent: the sensors cast at tick k with the walkers of k)
        # every beam hits, at the hull: the vehicle is inside the walker
        for k in range(ONSET_TICK, int(DURATION_S * RATE_HZ)):
            (r,) = beams[k]
            for b in BEAMS:
                self.assertEqual(r[b + "_hit"], "1", "tick %d beam %s" % (k, b))
                self.assertAlmostEqual(float(r[b + "_range_m"]), SELF_RADIUS_M, places=9,
                                       msg="tick %d beam %s" % (k, b))
        # AND in the scenario's world the beams at the onset tick see what the walls give
        (r,) = plain[ONSET_TICK]
        self.assertLess(sum(r[b + "_hit"] == "1" for b in BEAMS), len(BEAMS))

    def test_the_detector_is_blind_through_the_walker(self):
        frames = harness.rows(self.shadow, "sensors_detections.csv")
        plain = harness.rows(self.plain, "sensors_detections.csv")
        onset_s = ONSET_TICK / RATE_HZ
        seen = [r for r in frames if float(r["measurement_time_s"]) >= onset_s - 1e-9]
        # THEN every frame that shows the world from the onset on (its measurement time; the
        # frames lag 50 ms) has no detection: the person is occluded by the walker
        self.assertGreater(len(seen), 100)
        self.assertTrue(all(int(r["count"]) == 0 for r in seen))
        # AND the frames measured just before the onset still saw the person
        before = [r for r in frames if onset_s - 1.0 <= float(r["measurement_time_s"]) < onset_s]
        self.assertTrue(any(int(r["count"]) > 0 for r in before))
        # AND in the scenario's world the same stretch is seen (not a wall's occlusion)
        same = [r for r in plain if float(r["measurement_time_s"]) >= onset_s - 1e-9]
        self.assertGreater(sum(int(r["count"]) > 0 for r in same), len(same) // 2)

    def test_the_dynamics_tells_the_crash_into_the_walker(self):
        m = harness.metrics(self.shadow)
        walker = [c for c in m["crash_events"] if c["hit"] == "walker"]
        # THEN the first crash is into walker 0 (the shadow: the scenario has none), on the onset
        # tick, told against the world role's walkers of that tick
        self.assertGreater(len(walker), 0, m["crash_events"])
        self.assertEqual(walker[0]["hit_index"], 0)
        self.assertEqual(walker[0]["tick"], ONSET_TICK)
        self.assertLess(walker[0]["clearance_m"], 0.0)
        # AND the recorder measured the clearance to the same walkers (below zero: inside)
        self.assertLess(m["min_walker_clearance_m"], 0.0)
        plain = harness.metrics(self.plain)
        self.assertEqual([c for c in plain["crash_events"] if c["hit"] == "walker"], [])
        self.assertIsNone(plain["min_walker_clearance_m"])

    def test_separate_processes_record_the_same_bytes(self):
        # THEN the shadow world over DDS between processes records what the composed run did
        self.assertEqual(self.separate_run.returncode, 3,
                         self.separate_run.stdout + self.separate_run.stderr)
        for name in ("vehicle_state.csv", "sensors_proximity.csv", "sensors_detections.csv",
                     "world_walkers.csv", "sim_events.csv"):
            with open(os.path.join(self.shadow, name)) as a, \
                    open(os.path.join(self.separate, name)) as b:
                self.assertEqual(a.read(), b.read(), name)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
