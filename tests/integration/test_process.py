"""deploy/run.sh as a process manager: Ctrl-C leaves no process behind and readable files; a
bad scenario is refused naming the key, before any service starts; a service that fails makes
the run fail; wind on a vehicle the air cannot act on is warned of."""
import os
import re
import signal
import subprocess
import sys
import time
import unittest

import harness


class Process(unittest.TestCase):
    def test_sigint_leaves_no_process_behind(self):
        work = harness.scratch("sigint")
        # Realtime: 60 s of wall clock, so the run is surely in flight when interrupted.
        scenario = harness.derived_scenario(
            "scenario1_sine", os.path.join(work, "s.yaml"),
            [("duration_s: 30.0", "duration_s: 60.0"), ("mode: lockstep", "mode: realtime")])
        out = os.path.join(work, "run")
        p = subprocess.Popen([harness.RUN_SH, scenario, "--out", out, "--domain",
                              str(harness.domain()), "--no-build"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 60
        while time.time() < deadline and not os.path.exists(os.path.join(out, "progress")):
            time.sleep(0.2)
        self.assertTrue(os.path.exists(os.path.join(out, "progress")), "the run never started")
        time.sleep(2.0)
        p.send_signal(signal.SIGINT)
        stdout, stderr = p.communicate(timeout=30)
        self.assertNotEqual(p.returncode, 0)
        pids = [int(x) for x in re.findall(r"\(pid (\d+)\)", stdout)]
        self.assertGreaterEqual(len(pids), 4, stdout)
        for pid in pids:
            self.assertFalse(harness.alive(pid), "service pid %d survived Ctrl-C" % pid)
        # What was recorded until then is complete and readable: every row has every column.
        states = harness.rows(out, "vehicle_state.csv")
        self.assertGreater(len(states), 50)
        self.assertTrue(all(None not in r.values() for r in states))
        self.assertTrue(os.path.exists(os.path.join(out, "metrics.json")))
        harness.metrics(out)

    def test_bad_scenario_is_refused_before_anything_starts(self):
        work = harness.scratch("bad")
        scenario = harness.derived_scenario("scenario1_sine", os.path.join(work, "bad.yaml"),
                                            [("max_tilt: 0.6", "max_tilt: 3.0")])
        out = os.path.join(work, "run")
        p = harness.run(scenario, out, check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("controller.max_tilt", p.stderr)
        self.assertIn("3", p.stderr)
        self.assertIn("bad.yaml", p.stderr)
        self.assertFalse(os.path.exists(out), "a service started for a refused scenario")

    def test_wind_on_a_vehicle_without_drag_is_warned_of_and_flown(self):
        # GIVEN the ideal plant (no air term) in a wind, from the file and from an override
        work = harness.scratch("calm")
        scenario = harness.derived_scenario(
            "scenario1_sine", os.path.join(work, "windy.yaml"),
            [("duration_s: 30.0", "duration_s: 6.0"),
             ("\nrun:", "\nwind: {mean_mps: [0.0, 3.0, 0.0]}\nrun:")])
        plain = harness.derived_scenario("scenario1_sine", os.path.join(work, "plain.yaml"),
                                         [("duration_s: 30.0", "duration_s: 6.0")])
        for name, args in (("file", (scenario,)),
                           ("set", (plain, "--set", "wind.gust_sigma_mps=1.0"))):
            p = harness.run(args[0], os.path.join(work, name), *args[1:], "--no-figures",
                            check=False)
            # THEN run.sh says the wind changes nothing, naming the keys, and flies it
            self.assertEqual(p.returncode, 0, p.stderr)
            warnings = [l for l in p.stderr.splitlines() if l.startswith("warning: ")]
            self.assertEqual(len(warnings), 1, p.stderr)
            self.assertIn("changes nothing", warnings[0])
            self.assertIn("vehicle.drag_quadratic", warnings[0])
        # AND a calm run has no warning
        p = harness.run(plain, os.path.join(work, "calm"), "--no-figures", check=False)
        self.assertNotIn("warning: ", p.stderr)

    def test_an_override_changes_one_section_of_an_aliased_pair_only(self):
        # GIVEN a scenario whose tracker section is an alias of its detector section (&d / *d)
        work = harness.scratch("alias")
        scenario = harness.derived_scenario(
            "scenario1_sine", os.path.join(work, "alias.yaml"),
            [("duration_s: 30.0", "duration_s: 6.0")])
        with open(scenario, "a") as f:
            f.write("\ndetector: &d {rate_hz: 20.0}\ntracker: *d\n")
        # WHEN a key of the detector only is overridden
        p = harness.run(scenario, os.path.join(work, "run"), "--no-figures",
                        "--set", "detector.fov_horizontal_rad=1.0", check=False)
        # THEN it flies: the override did not leak into the tracker, which has no such key
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertNotIn("unknown key", p.stderr)
        # AND an override a section refuses is named, without a line of a file nobody wrote
        p = harness.run(scenario, os.path.join(work, "bad"), "--no-figures",
                        "--set", "controller.max_tilt=3", check=False)
        self.assertEqual(p.returncode, 2)
        self.assertIn("controller.max_tilt = 3 is out of range", p.stderr)
        self.assertIn("(overrides: controller.max_tilt=3)", p.stderr)
        self.assertNotRegex(p.stderr, r"with the overrides:\d")

    def test_failing_service_fails_the_run(self):
        work = harness.scratch("failing")
        scenario = harness.derived_scenario("scenario1_sine", os.path.join(work, "s.yaml"),
                                            [("duration_s: 30.0", "duration_s: 6.0")])
        failing = os.path.join(work, "dies")
        with open(failing, "w") as f:
            f.write("#!/bin/sh\necho 'simulated failure' >&2\nexit 3\n")
        os.chmod(failing, 0o755)
        out = os.path.join(work, "run")
        start = time.time()
        p = harness.run(scenario, out, "--swap", "target=" + failing, check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("target", p.stderr)
        self.assertIn("exit status 3", p.stderr)
        self.assertLess(time.time() - start, 60)

    def test_malformed_qos_file_is_refused_naming_it(self):
        work = harness.scratch("badqos")
        bad = os.path.join(work, "profiles.xml")
        with open(os.path.join(harness.ROOT, "deploy", "qos", "profiles.xml")) as f:
            text = f.read()
        with open(bad, "w") as f:
            f.write(text.replace("<kind>RELIABLE</kind>", "<kind>SOMETIMES</kind>", 1))
        exe = os.path.join(harness.BIN, "uav_controller")
        p = subprocess.run([exe, "--scenario", os.path.join(harness.SCENARIOS,
                                                            "scenario1_sine.yaml"),
                            "--domain", str(harness.domain()), "--qos", bad],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(p.returncode, 1)
        self.assertIn(bad + ": not a valid Fast DDS XML profiles file", p.stderr)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
