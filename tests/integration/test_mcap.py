"""run.mcap read by the MCAP TypeScript library, as Foxglove reads a file: mcap_reader.mjs runs
@mcap/core 2.2's McapIndexedReader in Node, with fzstd for the zstd chunks (the packages are
installed with npm into the build tree on first use; the test is skipped when npm cannot reach
its registry).

A 30 s lockstep flight of scenario 3 (every topic, some 5 MB of messages: several chunks).
Checks:
  - uav_mcap_info accepts the file: zstd chunks, every chunk CRC, message index and the chunk
    index checked, statistics agree;
  - the TypeScript reader opens it by its footer and summary: the statistics and the chunk index
    name the same chunks, every channel has its omgidl schema;
  - over the whole run its count per channel is what metrics.json says the recorder received;
  - two time ranges read through the chunk index (one with the latched map, the path and the
    readiness acks at time 0, one in the middle of the flight) hold, per channel, exactly the
    rows of that range in the topic's CSV (log time = the row's simulation time);
  - uav_mcap_info --range reads the same counts through our reader's index, reading only some
    of the chunks."""
import csv
import json
import math
import os
import re
import shutil
import subprocess
import sys
import unittest

import harness

READER = os.path.join(os.path.dirname(os.path.abspath(__file__)), "mcap_reader.mjs")
MCAP_INFO = os.path.join(harness.BIN, "uav_mcap_info")
# The npm packages, beside the build tree's bin/ (installed once, kept between runs).
NODE_DIR = harness.node_dir("mcap")
PACKAGES = ["@mcap/core@2.2", "fzstd@0.1"]
# The topics with one CSV row per sample, time_s in each row.
CSV_OF = {t: t.replace("/", "_") + ".csv" for t in (
    "sim/clock", "sim/end", "vehicle/state", "sim/events", "target/state", "sensors/proximity",
    "avoidance/command", "control/motors", "control/debug", "control/status")}
# Latched, recorded at log time 0.
AT_ZERO = ("world/octomap", "target/path")
DT = 0.01  # scenario 3's run.rate_hz is 100






def log_time_ns(time_s):
    """The recorder's log time of a sample: llround(max(0, time_s) * 1e9)."""
    return int(math.floor(max(0.0, time_s) * 1e9 + 0.5))


def csv_counts(out, start_ns, end_ns):
    """Per topic, the CSV rows (samples) whose log time is in [start_ns, end_ns]."""
    counts = {}
    for topic, name in CSV_OF.items():
        counts[topic] = sum(1 for r in harness.rows(out, name)
                            if start_ns <= log_time_ns(float(r["time_s"])) <= end_ns)
    for topic in AT_ZERO:
        counts[topic] = 1 if start_ns == 0 else 0
    # The world's walkers: one sample a tick, as the state (scenario 3 has none, so each is empty
    # and no world_walkers.csv is written: the file is for worlds with walkers).
    counts["world/walkers"] = counts["vehicle/state"]
    # The acks, sorted in sim_ack.csv, are recorded at their tick's time (tick -1 at 0).
    for r in harness.rows(out, "sim_ack.csv"):
        topic = "sim/ack/" + r["service"]
        t = log_time_ns(max(int(r["tick"]), 0) * DT)
        counts[topic] = counts.get(topic, 0) + (1 if start_ns <= t <= end_ns else 0)
    return counts


class Mcap(unittest.TestCase):
    def read_ts(self, path, start_ns, end_ns):
        p = subprocess.run(["node", READER, NODE_DIR, path, str(start_ns), str(end_ns)],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)
        self.assertEqual(p.returncode, 0, "the MCAP TypeScript reader refused %s:\n%s" % (
            path, p.stderr))
        return json.loads(p.stdout)

    def test_the_typescript_indexed_reader_reads_a_time_range_through_the_chunk_index(self):
        if shutil.which("node") is None:
            self.fail("node is not installed: deploy/install-deps.sh --tests installs nodejs and "
                      "npm")
        harness.ensure_npm_packages(self, NODE_DIR, PACKAGES)
        work = harness.scratch("mcap")
        scenario = harness.derived_scenario("scenario3_heuristics", os.path.join(work, "s.yaml"),
                                            [("duration_s: 40.0", "duration_s: 30.0")])
        out = os.path.join(work, "run")
        harness.run(scenario, out)
        path = os.path.join(out, "run.mcap")
        m = harness.metrics(out)

        # Our reader accepts it: chunked, compressed, every index and CRC checked.
        info = subprocess.run([MCAP_INFO, path], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True)
        self.assertEqual(info.returncode, 0, info.stdout)
        chunks = re.search(r"^chunks: (\d+) \(zstd (\d+)\)", info.stdout, re.M)
        self.assertIsNotNone(chunks, info.stdout)
        self.assertGreaterEqual(int(chunks.group(1)), 3, info.stdout)
        self.assertIn("footer present, statistics agree, data CRC ok, summary CRC ok, chunk CRCs "
                      "ok, message indexes agree, chunk index agrees", info.stdout)

        # The whole run: the TypeScript reader's counts are what the recorder received.
        whole = self.read_ts(path, 0, 2**63 - 1)
        print("run.mcap: %d bytes, %d chunks %s, %d messages" % (
            os.path.getsize(path), whole["chunks"], whole["compression"],
            whole["statistics"]["messageCount"]))
        self.assertEqual(whole["chunks"], int(chunks.group(1)))
        self.assertEqual(whole["statistics"]["chunkCount"], whole["chunks"])
        self.assertEqual(whole["compression"], {"zstd": whole["chunks"]})
        self.assertEqual(whole["header"]["library"].split()[0], "uav-follow")
        for ch in whole["channels"].values():
            self.assertEqual(ch["encoding"], "cdr", ch)
            self.assertTrue(ch["schema"] and ch["schema"].startswith("uav::msg::"), ch)
        self.assertEqual(sum(whole["counts"].values()), whole["statistics"]["messageCount"])
        for topic, n in whole["counts"].items():
            self.assertEqual(n, m["samples_received"][topic], topic)
        self.assertEqual(whole["counts"]["vehicle/state"], 3000)
        # Chunks in file order: the first holds the first samples (log time 0), and none spans
        # the run unless its samples do: each at most a third of it (the data chunks fill in a
        # few seconds, the sorted acks go in chunks of 5 s of log time each).
        spans = [(int(a), int(b)) for a, b in whole["chunkSpans"]]
        print("chunk spans [s]:", [(a / 1e9, b / 1e9) for a, b in spans])
        self.assertEqual(spans[0][0], 0)
        run_ns = int(whole["statistics"]["messageEndTime"])
        for a, b in spans:
            self.assertLessEqual(b - a, run_ns / 3, spans)
        # Its metadata and attachment, through the summary's indexes: the run (scenario, seed,
        # run id, mode, the time base and tick 0's wall clock), the headline of metrics.json,
        # and the scenario flown, byte for byte.
        run, figures = whole["metadata"]["run"], whole["metadata"]["metrics"]
        self.assertEqual(run["scenario"], m["scenario"])
        self.assertEqual(run["seed"], str(m["seed"]))
        self.assertEqual(run["mode"], "lockstep")
        self.assertTrue(run["run_id"], run)
        self.assertTrue(run["time_base"].startswith("simulation"), run)
        self.assertRegex(run["wall_clock_at_tick0_utc"], r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{9}Z$")
        self.assertEqual(figures["verdict"], m["verdict"])
        for key in ("distance_mean_m", "distance_rms_error_m", "distance_peak_m",
                    "min_clearance_m", "sim_time_s"):
            self.assertAlmostEqual(float(figures[key]), m[key], places=6, msg=key)
        self.assertEqual(int(figures["evaluated_ticks"]), m["evaluated_ticks"])
        with open(os.path.join(out, "scenario.yaml")) as f:
            self.assertEqual(whole["attachments"]["scenario.yaml"],
                             {"mediaType": "application/yaml", "text": f.read()})

        # Two ranges through the index, against the CSV rows of the same range.
        for start_s, end_s in ((0.0, 0.5), (10.0, 12.0)):
            start_ns, end_ns = log_time_ns(start_s), log_time_ns(end_s)
            got = self.read_ts(path, start_ns, end_ns)
            want = csv_counts(out, start_ns, end_ns)
            self.assertEqual(got["counts"], {t: want.get(t, 0) for t in got["counts"]},
                             "range %s-%s s" % (start_s, end_s))
            for topic, n in want.items():
                if n > 0:
                    self.assertIn(topic, got["counts"], "no channel for %s" % topic)
            self.assertEqual(got["counts"]["vehicle/state"],
                             round((end_s - start_s) / DT) + 1)
            self.assertGreaterEqual(int(got["range"]["first"]), start_ns)
            self.assertLessEqual(int(got["range"]["last"]), end_ns)
            # uav_mcap_info --range: the same counts through our reader's index.
            ours = subprocess.run([MCAP_INFO, path, "--range", str(start_s), str(end_s)],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            self.assertEqual(ours.returncode, 0, ours.stdout)
            read = re.search(r"through the chunk index \((\d+) of (\d+) chunks read\)",
                             ours.stdout)
            self.assertIsNotNone(read, ours.stdout)
            counts = {t: int(n) for t, n in
                      re.findall(r"^  \d+: (\S+) (\d+) messages$",
                                 ours.stdout.split("\nrange ", 1)[1], re.M)}
            self.assertEqual(counts, got["counts"], ours.stdout)
            print("range %s-%s s: %d messages; uav_mcap_info read %s of %s chunks" % (
                start_s, end_s, sum(counts.values()), read.group(1), read.group(2)))
        # The flight's middle needs only the chunks that overlap it: at most the two its 2 s span
        # (the readiness acks, at log time 0, go to run.mcap at the end, sorted as in
        # sim_ack.csv, in a chunk of their own: no chunk of the flight's samples spans the run).
        self.assertLessEqual(int(read.group(1)), 2)
        self.assertLess(int(read.group(1)), int(read.group(2)))


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
