"""The example role of tests/example_role, registered in one place (tests/CMakeLists.txt), is a
role everywhere: in the registry and topic table, in uav_scenario's sections and in run.sh's
--help, in the DDS Security permissions of make-keys.sh, and in a run, composed and in separate
processes, where it answers every tick on sim/ack/example and the recorder records it."""
import json
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
import harness  # noqa: E402

SCENARIO_TOOL = os.path.join(harness.BIN, "uav_scenario")


def tool(*args):
    return subprocess.run([SCENARIO_TOOL, *args], check=True, stdout=subprocess.PIPE,
                          text=True).stdout


def with_example(path, extra=""):
    """scenario 3, 2 s, with services.example and an example: section."""
    return harness.derived_scenario(
        "scenario3_heuristics", path,
        [("duration_s: 40.0", "duration_s: 2.0"), ("settle_s: 5.0", "settle_s: 1.0"),
         ("services:\n", "example:\n  min_height_m: 0.3\n%sservices:\n  example: uav_example\n"
          % extra)])


class ExampleRole(unittest.TestCase):
    def test_the_registry_and_the_tools_know_it(self):
        roles = {r["name"]: r for r in json.loads(tool("roles", "--json"))}
        self.assertIn("example", roles)
        self.assertEqual(roles["example"]["executables"], ["uav_example"])
        self.assertTrue(roles["example"]["answers_ticks"])
        topics = {t["name"]: t for t in json.loads(tool("topics", "--json"))}
        self.assertEqual(topics["sim/ack/example"]["type"], "uav::msg::LockstepAck")
        self.assertIn("example.min_height_m", tool("params"))
        self.assertRegex(tool("--help"), r"Roles \(uav_scenario roles\): [a-z, ]*\bexample\b")
        helped = subprocess.run([harness.RUN_SH, "--help", "--bin", harness.BIN], check=True,
                                stdout=subprocess.PIPE, text=True).stdout
        self.assertRegex(helped, r"play ROLE \([a-z, \n]*\bexample\b")
        table = subprocess.run([os.path.join(harness.ROOT, "tools", "topic-table"), "--bin",
                                harness.BIN, "--print"], check=True, stdout=subprocess.PIPE,
                               text=True).stdout
        self.assertRegex(table, r"\| `sim/ack/example` \| `LockstepAck` \| uav_example \|")

    def test_its_section_is_checked_and_an_unknown_one_names_it(self):
        work = harness.scratch("example-check")
        bad = with_example(os.path.join(work, "bad.yaml"), "  min_height: 2\n")
        p = subprocess.run([SCENARIO_TOOL, "check", bad], stderr=subprocess.PIPE, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertIn("example.min_height", p.stderr)
        typo = harness.derived_scenario("scenario1_line", os.path.join(work, "typo.yaml"),
                                        [("services:\n", "exampel:\n  rate_hz: 0\nservices:\n")])
        p = subprocess.run([SCENARIO_TOOL, "check", typo], stderr=subprocess.PIPE, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertRegex(p.stderr, r"exampel: unknown section \(sections: [^)]*example")

    def test_make_keys_grants_it_its_ack_topic(self):
        work = harness.scratch("example-keys")
        env = dict(os.environ, UAV_BIN=harness.BIN)
        subprocess.run([os.path.join(harness.ROOT, "deploy", "security", "make-keys.sh"),
                        os.path.join(work, "keys")], check=True, env=env,
                       stdout=subprocess.PIPE)
        with open(os.path.join(work, "keys", "example", "permissions.xml")) as f:
            permissions = f.read()
        self.assertIn("CN=example", permissions)
        self.assertIn("<topic>sim/ack/example</topic>", permissions)

    def flies(self, *extra):
        work = harness.scratch("example-run")
        scenario = with_example(os.path.join(work, "s.yaml"))
        out = os.path.join(work, "run")
        harness.run(scenario, out, *extra)
        ticks = {int(r["tick"]) for r in harness.rows(out, "sim_clock.csv")
                 if r["end_of_run"] == "0"}
        self.assertEqual(len(ticks), 200)  # 2 s at 100 Hz
        acks = [int(r["tick"]) for r in harness.rows(out, "sim_ack.csv")
                if r["service"] == "example"]
        # Its answers: ready (tick -1), then every tick of the run, once each, recorded.
        self.assertEqual(sorted(acks), sorted(ticks | {-1}))
        info = subprocess.run([os.path.join(harness.BIN, "uav_mcap_info"),
                               os.path.join(out, "run.mcap")], check=True,
                              stdout=subprocess.PIPE, text=True).stdout
        self.assertRegex(info, r"sim/ack/example \[cdr, schema uav::msg::LockstepAck\] 201 messages")
        return out

    def test_composed_run(self):
        self.flies("--composed")

    def test_separate_processes(self):
        out = self.flies()
        with open(os.path.join(out, "logs", "example.log")) as f:
            self.assertRegex(f.read(), r"airborne ticks [1-9]")


if __name__ == "__main__":
    unittest.main()
