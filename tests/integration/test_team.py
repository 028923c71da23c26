"""Many vehicles in one run: scenario 9 (three drones, each following its own person across a
pillar field) and scenario 10 (three drones in formation behind one person) fly without a crash
or a contact between drones, every vehicle is recorded and measured, separate processes record
the same bytes as the composed process, and two drones sent to one place do touch: a crash
naming both."""
import filecmp
import os
import unittest

import harness


def csvs(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".csv"))


class Team(unittest.TestCase):
    def check_team(self, m, count):
        team = m["team"]
        print("team:", team)
        for v in m["vehicles"]:
            print("  vehicle %d:" % v["vehicle_id"],
                  {k: v[k] for k in ("distance_mean_m", "distance_rms_error_m", "distance_peak_m",
                                     "min_clearance_m", "evaluated_ticks")})
        self.assertEqual(m["verdict"], "ok")
        self.assertEqual(team["vehicle_count"], count)
        self.assertEqual(team["crashes"], 0)
        self.assertEqual(team["vehicle_contacts"], 0)
        self.assertGreater(team["min_vehicle_separation_m"], 0.0)
        self.assertEqual(len(m["vehicles"]), count)
        for v in m["vehicles"]:
            self.assertGreater(v["evaluated_ticks"], 1000)
            self.assertEqual(v["crashes"], 0)
            self.assertGreater(v["min_clearance_m"], 0.0)

    def test_scenario9_three_drones_three_people_no_contact_same_bytes_in_both_modes(self):
        work = harness.scratch("s9")
        scenario = os.path.join(harness.SCENARIOS, "scenario9_team.yaml")
        composed, separate = os.path.join(work, "composed"), os.path.join(work, "separate")
        harness.run(scenario, composed, "--composed", "--no-figures", "--duration", "25")
        m = harness.metrics(composed)
        self.check_team(m, 3)
        # Each follows its own person: 1.2 m behind on average, never farther than 1.8 m.
        ids = [v["vehicle_id"] for v in m["vehicles"]]
        self.assertEqual(ids, [1, 2, 3])
        for v in m["vehicles"]:
            self.assertLess(abs(v["distance_mean_m"] - 1.2), 0.1, v)
            self.assertLess(v["distance_peak_m"], 1.8, v)
        # Every vehicle is in the record: a sample per vehicle per tick.
        states = harness.rows(composed, "vehicle_state.csv")
        self.assertEqual(sorted(set(r["vehicle_id"] for r in states)), ["1", "2", "3"])
        self.assertEqual(len(states), 3 * 2500)
        # Separate processes: the same bytes (the keyed lockstep is deterministic across modes).
        harness.run(scenario, separate, "--no-figures", "--duration", "25")
        self.assertEqual(csvs(composed), csvs(separate))
        _, mismatch, errors = filecmp.cmpfiles(composed, separate, csvs(composed), shallow=False)
        self.assertEqual((mismatch, errors), ([], []))

    def test_scenario10_formation_keeps_its_places_without_contact(self):
        work = harness.scratch("s10")
        out = os.path.join(work, "run")
        harness.run(os.path.join(harness.SCENARIOS, "scenario10_formation.yaml"), out,
                    "--composed", "--no-figures", "--duration", "25")
        m = harness.metrics(out)
        self.check_team(m, 3)
        # One person for all: the leader 1.2 m behind it, each wing 2.0 m behind and 1.1 m to a
        # side of the walked path, about hypot(2.0, 1.1) = 2.28 m from the person.
        lead, left, right = m["vehicles"]
        self.assertLess(abs(lead["distance_mean_m"] - 1.2), 0.1, lead)
        for wing in (left, right):
            self.assertLess(abs(wing["distance_mean_m"] - 2.28), 0.2, wing)
        # The wings stay on their sides: left of the leader, right of it, all the way.
        states = harness.rows(out, "vehicle_state.csv")
        by_tick = {}
        for r in states:
            by_tick.setdefault(r["tick"], {})[r["vehicle_id"]] = float(r["y_m"])
        late = [t for t in by_tick.values() if len(t) == 3][500:]
        self.assertTrue(all(t["2"] > t["1"] > t["3"] for t in late))

    def test_scenario9_over_two_hosts_records_what_one_host_records(self):
        # Three vehicles, their controllers and avoidance on a companion host (a network
        # namespace, discovery through the server): the keyed lockstep crosses hosts unchanged.
        if os.geteuid() != 0:
            self.skipTest("network namespaces need root")
        work = harness.scratch("s9hosts")
        scenario = os.path.join(harness.SCENARIOS, "scenario9_team.yaml")
        one, two = os.path.join(work, "one"), os.path.join(work, "two")
        harness.run(scenario, one, "--no-figures", "--duration", "10")
        harness.run(scenario, two, "--no-figures", "--duration", "10", "--hosts",
                    "sim=dynamics,sensors,target,recorder companion=controller,avoidance")
        self.assertEqual(harness.metrics(two)["team"]["vehicle_count"], 3)
        self.assertEqual(csvs(one), csvs(two))
        _, mismatch, errors = filecmp.cmpfiles(one, two, csvs(one), shallow=False)
        self.assertEqual((mismatch, errors), ([], []))

    def test_two_drones_sent_to_one_place_touch_and_both_tell_the_crash(self):
        # GIVEN scenario 1 (no beams, no avoidance) with a second drone sharing the person and the
        # place behind it
        work = harness.scratch("contact")
        scenario = harness.derived_scenario(
            "scenario1_line", os.path.join(work, "two.yaml"),
            [("services:", "vehicles:\n  - {initial_position_m: [-2.0, 0.5, 0.2]}\n"
              "  - {initial_position_m: [-2.0, -0.5, 0.2], follows: 1}\n\nservices:")])
        out = os.path.join(work, "run")
        # WHEN it flies (a crash makes run.sh exit non-zero)
        p = harness.run(scenario, out, "--composed", "--no-figures", "--duration", "12",
                        check=False)
        self.assertNotEqual(p.returncode, 0)
        m = harness.metrics(out)
        # THEN the two touch: a crash told by each, naming the other, and one contact
        self.assertEqual(m["verdict"], "crashed")
        self.assertGreaterEqual(m["team"]["vehicle_contacts"], 1)
        self.assertLess(m["team"]["min_vehicle_separation_m"], 0.0)
        events = [e for e in harness.rows(out, "sim_events.csv") if e["kind"] == "crash"]
        told = {(e["vehicle_id"], e["hit"], e["hit_index"]) for e in events}
        self.assertIn(("1", "vehicle", "2"), told)
        self.assertIn(("2", "vehicle", "1"), told)


if __name__ == "__main__":
    unittest.main()
