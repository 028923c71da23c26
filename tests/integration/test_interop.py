"""Another DDS vendor plays roles of a run (interop/cyclone: Cyclone DDS, in C), over the same IDL
topics and the same service protocol (sim/hello, readiness, the acks on sim/ack/ROLE):
  - its target in place of uav_target_scripted records the same bytes in every CSV;
  - its observer, announced by run.observers, receives every vehicle/state tick;
  - its target built from a mutated IDL (one more field in TargetState) is refused by the type
    hashes of sim/hello, naming the topic, the type and the executable."""
import json
import os
import subprocess
import sys
import time
import unittest

import harness

# The executables under test: ctest's UAV_BIN (harness.BIN), else the default build tree.
BIN = getattr(harness, "BIN", os.path.join(harness.ROOT, "build", "bin"))
TARGET = os.path.join(BIN, "uav_cyclone_target")
TARGET_MISMATCH = os.path.join(BIN, "uav_cyclone_target_mismatch")
OBSERVER = os.path.join(BIN, "uav_cyclone_observer")

RATE_HZ = 100.0  # scenario1_line's run.rate_hz
SHORT_S = 10.0  # [s] the observer's and the mismatch's runs: long enough, and fast
ROSTER = "services.csv"  # the recorder's list of who played each role


def first_difference(path_a, path_b):
    """(line number, line of a, line of b) of the first difference of two text files, or None."""
    with open(path_a, "rb") as f:
        a = f.read().split(b"\n")
    with open(path_b, "rb") as f:
        b = f.read().split(b"\n")
    for i in range(max(len(a), len(b))):
        la = a[i] if i < len(a) else b"<end of file>"
        lb = b[i] if i < len(b) else b"<end of file>"
        if la != lb:
            return i + 1, la.decode(errors="replace"), lb.decode(errors="replace")
    return None


def run_text(out, p):
    """run.sh's stdout and stderr and every log of the run directory, one string per source."""
    texts = {"run.sh stdout": p.stdout, "run.sh stderr": p.stderr}
    logs = os.path.join(out, "logs")
    for name in sorted(os.listdir(logs)) if os.path.isdir(logs) else []:
        with open(os.path.join(logs, name), errors="replace") as f:
            texts["logs/" + name] = f.read()
    return texts


class Interop(unittest.TestCase):
    def setUp(self):
        for exe in (TARGET, TARGET_MISMATCH, OBSERVER):
            self.assertTrue(os.access(exe, os.X_OK),
                            "%s is not built (interop/cyclone, target %s)" % (
                                exe, os.path.basename(exe)))

    def test_cyclone_target_records_the_same_bytes(self):
        work = harness.scratch("interop-target")
        ours, theirs = os.path.join(work, "fastdds"), os.path.join(work, "cyclone")
        harness.run("scenario1_line", ours)
        p = harness.run("scenario1_line", theirs, "--swap", "target=" + TARGET)
        self.assertIn("uav_cyclone_target", p.stdout)
        with open(os.path.join(theirs, "logs", "target.log"), errors="replace") as f:
            log = f.read()
        self.assertNotIn("refused", log)
        files_a = sorted(f for f in os.listdir(ours) if f.endswith(".csv"))
        files_b = sorted(f for f in os.listdir(theirs) if f.endswith(".csv"))
        self.assertEqual(files_a, files_b, "the two runs recorded different CSV files")
        for needed in ("target_state.csv", "target_path.csv", "vehicle_state.csv", "sim_ack.csv"):
            self.assertIn(needed, files_a)
        # services.csv is the run's roster (service, executable, done): the one CSV that names
        # who played each role, so it must differ in the target's executable, and only there.
        # Its done = 1 says the Cyclone target's done hello reached the recorder.
        with open(os.path.join(ours, ROSTER)) as f:
            roster = f.read()
        with open(os.path.join(theirs, ROSTER)) as f:
            their_roster = f.read()
        self.assertIn('"target","uav_target_scripted",1\n', roster)
        self.assertEqual(their_roster, roster.replace('"target","uav_target_scripted"',
                                                      '"target","uav_cyclone_target"'),
                         "%s: the runs differ beyond the target's executable" % ROSTER)
        for name in files_a:
            if name == ROSTER:
                continue
            diff = first_difference(os.path.join(ours, name), os.path.join(theirs, name))
            if diff is not None:
                line, a, b = diff
                self.fail("%s differs at line %d:\n  uav_target_scripted: %s\n"
                          "  uav_cyclone_target:  %s\n(runs in %s)" % (name, line, a, b, work))
        ticks = len(harness.rows(theirs, "target_state.csv"))
        print("uav_cyclone_target: %d CSV files byte-identical (and %s but for the target's "
              "executable), %d target/state rows" % (len(files_a) - 1, ROSTER, ticks))
        self.assertEqual(ticks, 3000)  # 30 s at 100 Hz

    def test_cyclone_observer_receives_every_tick(self):
        work = harness.scratch("interop-observer")
        scenario = harness.derived_scenario(
            "scenario1_line", os.path.join(work, "s.yaml"),
            [("duration_s: 30.0", "duration_s: %.1f\n  observers: 1" % SHORT_S)])
        result = os.path.join(work, "observer.json")
        out = os.path.join(work, "run")
        with open(os.path.join(work, "observer.log"), "w") as log:
            # Started first: the run waits for its hello and its readiness before tick 0.
            observer = subprocess.Popen(
                [OBSERVER, "--domain", str(harness.domain()), "--out", result, "--vehicle-id", "1",
                 "--name", "observer/cyclone", "--wait-roles", "dynamics",
                 "--ready-timeout", "120", "--run-id", "interop-observer"],
                stdout=log, stderr=subprocess.STDOUT)
            try:
                harness.run(scenario, out, run_id="interop-observer")
                code = observer.wait(timeout=60)
            finally:
                if observer.poll() is None:
                    observer.terminate()
                    observer.wait(timeout=10)
        with open(os.path.join(work, "observer.log")) as f:
            observer_log = f.read()
        self.assertEqual(code, 0, "uav_cyclone_observer exited %s:\n%s" % (code, observer_log))
        with open(result) as f:
            summary = json.load(f)
        n = int(round(SHORT_S * RATE_HZ))
        print("uav_cyclone_observer:", {k: summary[k] for k in (
            "first_tick", "last_tick", "count", "missing_count", "end_of_run_tick")})
        self.assertEqual(summary["end_of_run_tick"], n)
        self.assertEqual(summary["first_tick"], 0)
        self.assertEqual(summary["last_tick"], n - 1)
        self.assertEqual(summary["missing_count"], 0, "missing ticks: %s" % summary["missing"])
        self.assertEqual(summary["count"], n)
        # The run counted it: its readiness answer is in the recorded handshake.
        acks = harness.rows(out, "sim_ack.csv")
        self.assertIn(("observer/cyclone", "-1"), [(r["service"], r["tick"]) for r in acks])

    def test_a_mismatched_type_is_refused_naming_it(self):
        work = harness.scratch("interop-mismatch")
        scenario = harness.derived_scenario(
            "scenario1_line", os.path.join(work, "s.yaml"),
            [("duration_s: 30.0", "duration_s: %.1f\n  ready_timeout_s: 10.0" % SHORT_S)])
        out = os.path.join(work, "run")
        start = time.monotonic()
        p = harness.run(scenario, out, "--swap", "target=" + TARGET_MISMATCH, check=False,
                        timeout=300)
        elapsed_s = time.monotonic() - start
        texts = run_text(out, p)
        self.assertNotEqual(p.returncode, 0, "the run with a mismatched TargetState succeeded")
        # One message names all three: the topic, the type and the executable.
        naming = [(source, line) for source, text in texts.items() for line in text.splitlines()
                  if "target/state" in line and "uav::msg::TargetState" in line
                  and "uav_cyclone_target_mismatch" in line]
        everything = "\n".join("--- %s\n%s" % (k, v[-3000:]) for k, v in texts.items())
        self.assertTrue(naming, "no message names target/state, uav::msg::TargetState and "
                                "uav_cyclone_target_mismatch:\n" + everything)
        print("refused in %.1f s (run.sh exit %d); %s: %s" % (
            elapsed_s, p.returncode, naming[0][0], naming[0][1].strip()))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
