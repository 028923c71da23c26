"""Lockstep under load: scenarios 3, 7 and 9 flown in separate processes with both cores
saturated (stress-ng) and the recorder stopped (SIGSTOP) twice for 2 s each, as a starved
process is, record every CSV and every metric (timing aside) byte for byte as the idle composed
run does; and scenario 9 over two hosts under the same load, where the machine allows it. A slow
or starved participant delays a lockstep run; it never changes or drops what it records."""
import filecmp
import json
import os
import signal
import subprocess
import threading
import time
import unittest

import harness

DURATION = "15"
TIMING = ("wall_time_s", "real_time_factor", "service_time_us_per_tick")


def csvs(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".csv"))


def untimed(out):
    m = harness.metrics(out)
    for k in TIMING:
        m.pop(k, None)
    return json.dumps(m, sort_keys=True)


def pause_recorder(out, pauses, seconds):
    """Stops the run's recorder `pauses` times for `seconds` once the run flies; returns how
    many pauses it made."""
    done = []

    def work():
        pid = None
        for _ in range(600):
            p = subprocess.run(["pgrep", "-f", "uav_recorder.*" + out], stdout=subprocess.PIPE,
                               text=True)
            if p.stdout.split() and os.path.exists(os.path.join(out, "progress")):
                pid = int(p.stdout.split()[0])
                break
            time.sleep(0.05)
        if pid is None:
            return
        for _ in range(pauses):
            time.sleep(0.3)
            try:
                os.kill(pid, signal.SIGSTOP)
                time.sleep(seconds)
                os.kill(pid, signal.SIGCONT)
                done.append(1)
            except ProcessLookupError:
                return

    t = threading.Thread(target=work, daemon=True)
    t.start()
    return t, done


class Stress(unittest.TestCase):
    def hog(self):
        cores = os.cpu_count() or 2
        h = subprocess.Popen(["stress-ng", "--cpu", str(cores), "--timeout", "300s", "--quiet"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.addCleanup(lambda: (h.kill(), h.wait()))

    def same(self, a, b):
        self.assertEqual(csvs(a), csvs(b))
        _, mismatch, errors = filecmp.cmpfiles(a, b, csvs(a), shallow=False)
        self.assertEqual((mismatch, errors), ([], []), "%s against %s" % (b, a))
        self.assertEqual(untimed(a), untimed(b))
        m = harness.metrics(b)
        self.assertEqual(m["samples_lost_total"], 0, m["samples_lost"])

    def recovered_same(self, run, out):
        """uav_metrics made from RUN's run.mcap, to OUT: the figures and the ground truth's
        files are the recorder's (the samples of run.mcap in file order are those it took)."""
        p = subprocess.run([os.path.join(harness.BIN, "uav_metrics"), run, "--out", out],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.assertEqual(p.returncode, 0, p.stdout)
        rec, made = harness.metrics(run), harness.metrics(out)
        self.assertIsNone(rec["recovered_from"])
        self.assertEqual(made["recovered_from"]["file"], "run.mcap")
        self.assertTrue(made["recovered_from"]["finished"])
        self.assertIsNone(made["wall_time_s"])
        self.assertIsNone(made["real_time_factor"])
        # What only the recorder knows: the writers' own counts and the time the run took.
        for k in TIMING + ("recovered_from", "samples_written", "samples_lost",
                           "samples_lost_total", "samples_unreported", "samples_superseded",
                           "samples_superseded_total", "samples_by_writer"):
            rec.pop(k)
            made.pop(k)
        self.assertEqual(json.dumps(rec, sort_keys=True), json.dumps(made, sort_keys=True))
        for name in ("vehicle_clearance.csv", "world_footprint.csv"):
            self.assertTrue(filecmp.cmp(os.path.join(run, name), os.path.join(out, name),
                                        shallow=False), name)

    def test_loaded_and_starved_lockstep_records_what_an_idle_one_does(self):
        work = harness.scratch("stress")
        idle = {}
        for name in ("scenario3_heuristics", "scenario7_crowd", "scenario9_team"):
            idle[name] = os.path.join(work, name + "-idle")
            harness.run(os.path.join(harness.SCENARIOS, name + ".yaml"), idle[name], "--composed",
                        "--no-figures", "--duration", DURATION)
            self.recovered_same(idle[name], os.path.join(work, name + "-recovered"))
        self.hog()
        for name in idle:
            out = os.path.join(work, name + "-loaded")
            t, paused = pause_recorder(out, 2, 2.0)
            harness.run(os.path.join(harness.SCENARIOS, name + ".yaml"), out, "--no-figures",
                        "--duration", DURATION)
            t.join(30)
            print(name, "recorder paused", len(paused), "times; wall",
                  harness.metrics(out)["wall_time_s"], "s")
            self.assertGreaterEqual(len(paused), 1, "the run ended before the recorder was paused")
            self.same(idle[name], out)
        if os.geteuid() != 0:
            self.skipTest("two hosts need network namespaces (root)")
        out = os.path.join(work, "scenario9-hosts-loaded")
        harness.run(os.path.join(harness.SCENARIOS, "scenario9_team.yaml"), out, "--no-figures",
                    "--duration", DURATION, "--hosts",
                    "sim=dynamics,sensors,target,recorder companion=controller,avoidance")
        self.same(idle["scenario9_team"], out)

    def test_a_recorder_killed_mid_flight_leaves_all_but_the_last_second(self):
        # GIVEN a realtime flight of scenario 1 (a chunk of run.mcap takes more than 8 s of it to
        # fill) WHEN its recorder is killed (SIGKILL) 8 s in
        work = harness.scratch("killrec")
        out = os.path.join(work, "run")
        scenario = harness.derived_scenario("scenario1_line", os.path.join(work, "s.yaml"),
                                            [("mode: lockstep", "mode: realtime")])
        killed = []

        def kill():
            for _ in range(600):
                p = subprocess.run(["pgrep", "-f", "uav_recorder.*" + out],
                                   stdout=subprocess.PIPE, text=True)
                if p.stdout.split() and os.path.exists(os.path.join(out, "progress")):
                    time.sleep(8.0)
                    os.kill(int(p.stdout.split()[0]), signal.SIGKILL)
                    killed.append(time.monotonic())
                    return
                time.sleep(0.05)

        t = threading.Thread(target=kill, daemon=True)
        t.start()
        p = harness.run(scenario, out, "--no-figures", "--duration", "14", check=False)
        t.join(30)
        self.assertTrue(killed)
        self.assertNotEqual(p.returncode, 0, "a run whose recorder died is no success")
        # THEN every CSV holds whole rows only, up to at most a second before the kill
        states = harness.rows(out, "vehicle_state.csv")
        last_s = float(states[-1]["time_s"])
        print("vehicle_state.csv ends at", last_s, "s")
        self.assertGreater(last_s, 4.5)
        for name in csvs(out):
            with open(os.path.join(out, name)) as f:
                text = f.read()
            self.assertTrue(text.endswith("\n"), name)
        # and run.mcap is readable (unfinished: no footer) through all but the last second
        info = subprocess.run([os.path.join(harness.BIN, "uav_mcap_info"), os.path.join(out,
                              "run.mcap")], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                              text=True).stdout
        print(info[:400])
        line = [ln for ln in info.splitlines() if ln.startswith("log time:")][0]
        mcap_last_s = float(line.split("last")[1].split()[0])
        self.assertGreater(mcap_last_s, last_s - 1.5, info)
        # and metrics.json was made from it (uav_metrics, started by the launcher): the figures
        # of the part flown, the run incomplete, where they come from said
        self.assertIn("metrics.json made from run.mcap", p.stdout + p.stderr)
        m = harness.metrics(out)
        print("recovered:", m["recovered_from"], "evaluated ticks", m["evaluated_ticks"])
        self.assertEqual(m["verdict"], "incomplete")
        self.assertFalse(m["recovered_from"]["finished"])
        self.assertAlmostEqual(m["recovered_from"]["through_s"], mcap_last_s, places=6)
        self.assertGreater(m["evaluated_ticks"], 0)
        self.assertLess(abs(m["distance_mean_m"] - 1.2), 0.1)
        # and tools/report makes the page of the part flown, saying so
        r = subprocess.run([os.path.join(harness.ROOT, "tools", "report"), out], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
        self.assertEqual(r.returncode, 0, r.stdout)
        with open(os.path.join(out, "report.html")) as f:
            page = f.read()
        self.assertIn("made after the run by uav_metrics", page)
        self.assertIn("incomplete", page)


if __name__ == "__main__":
    unittest.main()
