"""Faults in realtime runs: services killed (SIGKILL) mid-flight and restarted by run.sh, or
frozen (SIGSTOP) and resumed. Asserted from the recording: the other services stay up, the
failsafe stage changes within the lease, the vehicle never collides and stays near its hold
point, a restarted planner gets the latched map again, and following resumes. In lockstep a
missing service fails the run loudly, naming it."""
import csv
import math
import os
import re
import signal
import subprocess
import sys
import time
import unittest

import harness

LEASE_S = 0.25  # controller.target_timeout / sensing_timeout of the shipped scenarios


def progress_time(out):
    try:
        with open(os.path.join(out, "progress")) as f:
            return float(f.read().split()[1])
    except (OSError, ValueError, IndexError):
        return 0.0


class RealtimeRun:
    """deploy/run.sh in the background, with the pids of its services."""

    def __init__(self, scenario, out, restart_delay=2):
        """restart_delay: UAV_RESTART_DELAY in s; None: run.sh's default."""
        env = dict(os.environ)
        env.pop("UAV_RESTART_DELAY", None)
        if restart_delay is not None:
            env["UAV_RESTART_DELAY"] = str(restart_delay)
        self.out = out
        self.proc = subprocess.Popen(
            [harness.RUN_SH, scenario, "--out", out, "--domain", str(harness.domain()),
             "--no-build"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
            start_new_session=True)
        self.pids = {}
        # Every service's line, up to the master's: dynamics starts last.
        while "dynamics" not in self.pids:
            line = self.proc.stdout.readline()
            if not line:
                break
            m = re.match(r"\s+(\w+): \S+ \(pid (\d+)\)", line)
            if m:
                self.pids[m.group(1)] = int(m.group(2))

    def wait_sim(self, t, timeout=120):
        deadline = time.time() + timeout
        while progress_time(self.out) < t:
            if time.time() > deadline or self.proc.poll() is not None:
                raise AssertionError("the run did not reach t = %.1f s" % t)
            time.sleep(0.05)

    def finish(self, timeout=180):
        try:
            stdout, stderr = self.proc.communicate(timeout=timeout)
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)
        return self.proc.returncode, stdout, stderr


def restarted_pid(out, role):
    """The pid of the process now playing `role` (run.sh logs each restart)."""
    out_pid = None
    for line in subprocess.run(["pgrep", "-f", "uav_.* --out %s" % out], stdout=subprocess.PIPE,
                               text=True).stdout.split():
        with open("/proc/%s/cmdline" % line, "rb") as f:
            if ("uav_" + role).encode() in f.read().split(b"\0")[0]:
                out_pid = int(line)
    if out_pid is None:
        raise AssertionError("no %s process in the run" % role)
    return out_pid


def table(out, name):
    return harness.rows(out, name)


def stages(out):
    return [(float(r["time_s"]), r["stage"]) for r in table(out, "control_status.csv")]


def first_after(seq, t0, stage):
    for t, s in seq:
        if t >= t0 and s == stage:
            return t
    return None


def gap_start(out, name, after):
    """Time of the last sample of `name` before its first gap longer than 0.1 s after `after`."""
    times = [float(r["time_s"]) for r in table(out, name)]
    for a, b in zip(times, times[1:]):
        if a >= after and b - a > 0.1:
            return a, b
    raise AssertionError("%s has no gap after %.1f s" % (name, after))


def check_sample_counts(test, out, restarted):
    """metrics.json of a realtime run with restarts: no samples_lost value below zero (each writer
    incarnation is counted against what came from it), the restarted roles' first incarnation
    unreported (it died without its counts), and samples_superseded reported apart. Returns the
    metrics."""
    m = harness.metrics(out)
    print("samples_lost:", m["samples_lost"], "total", m["samples_lost_total"])
    print("samples_unreported:", m["samples_unreported"])
    print("samples_superseded:", m["samples_superseded"], "total", m["samples_superseded_total"])
    for topic, n in m["samples_lost"].items():
        test.assertGreaterEqual(n, 0, "samples_lost of %s" % topic)
    test.assertGreaterEqual(m["samples_lost_total"], 0)
    for name, w in m["samples_by_writer"].items():
        for topic, n in (w["lost"] or {}).items():
            test.assertGreaterEqual(n, 0, "%s lost %d on %s" % (name, n, topic))
    for role in restarted:
        test.assertFalse(m["samples_by_writer"][role + "#1"]["reported"], role)
        test.assertIsNone(m["samples_by_writer"][role + "#1"]["lost"], role)
        test.assertTrue(m["samples_by_writer"][role + "#2"]["reported"], role)
    test.assertGreater(sum(m["samples_unreported"].values()), 0)
    # The recorder reads keep-all, reliable: from a writer that reported, nothing is lost.
    test.assertEqual(m["samples_lost_total"], 0)
    # Superseded: per topic read keep-last by a service that reported, apart from lost.
    test.assertIn("samples_superseded", m)
    test.assertIn("samples_superseded_total", m)
    for topic in ("vehicle/state", "target/state", "control/motors"):
        test.assertIn(topic, m["samples_superseded"])
    return m


def scenario(work, base, duration):
    return harness.derived_scenario(base, os.path.join(work, "s.yaml"), [
        ("mode: lockstep", "mode: realtime"),
        ("duration_s: 30.0" if base.startswith("scenario1") else "duration_s: 40.0",
         "duration_s: %.1f" % duration)])


class Faults(unittest.TestCase):
    def test_target_killed_and_restarted(self):
        work = harness.scratch("kill-target")
        out = os.path.join(work, "run")
        run = RealtimeRun(scenario(work, "scenario1_sine", 22.0), out, restart_delay=3)
        run.wait_sim(8.0)
        os.kill(run.pids["target"], signal.SIGKILL)
        code, stdout, stderr = run.finish()
        # Every service was restarted and ended well: the run as a whole succeeded.
        self.assertEqual(code, 0, stderr)
        self.assertIn("target died", stderr)
        self.assertIn("target restarted", stderr)
        check_sample_counts(self, out, ["target"])
        lost, back = gap_start(out, "target_state.csv", 7.0)
        seq = stages(out)
        predict = first_after(seq, lost, "predict")
        hold = first_after(seq, lost, "hold")
        resumed = first_after(seq, back, "follow")
        print("target lost at %.2f s: predict after %.3f s, hold after %.3f s, back at %.2f s, "
              "follow again at %.2f s" % (lost, predict - lost, hold - lost, back, resumed))
        self.assertLessEqual(predict - lost, LEASE_S + 0.1)   # the lease, plus a few ticks
        self.assertAlmostEqual(hold - lost, LEASE_S + 1.0, delta=0.1)  # + predict_s
        self.assertIsNotNone(resumed)
        # The QoS watch saw it too: the controller's reader reported the missed deadline and the
        # lost liveliness of target/state, and the writer coming back.
        with open(os.path.join(out, "logs", "controller.log")) as f:
            log = f.read()
        self.assertIn("target/state: deadline missed", log)
        self.assertIn("target/state: liveliness lost", log)
        self.assertIn("target/state: writer alive", log)
        self.assertNotIn("incompatible QoS", log)
        # The vehicle stays near its hold point while holding.
        debug = {round(float(r["time_s"]), 2): r for r in table(out, "control_debug.csv")}
        state = table(out, "vehicle_state.csv")
        held = [r for r in state if hold <= float(r["time_s"]) < back]
        hold_point = debug[round(float(held[-1]["time_s"]), 2)]
        point = (float(hold_point["setpoint_x_m"]), float(hold_point["setpoint_y_m"]),
                 float(hold_point["setpoint_z_m"]))
        away = [(float(r["time_s"]), math.dist((float(r["x_m"]), float(r["y_m"]), float(r["z_m"])),
                                              point)) for r in held]
        worst = max(d for _, d in away)
        # The bound: the hold point lies where braking over the 1 s blend (controller.resume)
        # stops the vehicle, so it is never farther than at the entry into hold (no overshoot,
        # 5 cm of slack), and once the blend is over it keeps station within 10 cm.
        settled = max(d for t, d in away if t >= hold + 1.5)
        print("distance from the hold point: %.3f m at entry, worst %.3f m, after the blend %.3f m"
              % (away[0][1], worst, settled))
        self.assertLessEqual(worst, away[0][1] + 0.05)
        self.assertLess(settled, 0.10)
        # Following resumes: the last 4 s are back near the follow distance.
        targets = {r["tick"]: r for r in table(out, "target_state.csv")}
        end = float(state[-1]["time_s"])
        tail = [abs(math.dist((float(r["x_m"]), float(r["y_m"])),
                              (float(targets[r["tick"]]["x_m"]), float(targets[r["tick"]]["y_m"])))
                    - 1.2) for r in state if float(r["time_s"]) > end - 4 and r["tick"] in targets]
        print("after resuming: worst |distance - 1.2| = %.3f m" % max(tail))
        self.assertLess(max(tail), 0.15)

    def test_sensors_and_avoidance_killed_target_frozen_in_the_obstacle_world(self):
        work = harness.scratch("kill-obstacles")
        out = os.path.join(work, "run")
        run = RealtimeRun(scenario(work, "scenario3_heuristics", 38.0), out, restart_delay=2)
        for role, t in (("sensors", 7.0), ("avoidance", 13.0)):
            run.wait_sim(t)
            os.kill(run.pids[role], signal.SIGKILL)
            time.sleep(0.3)
        run.wait_sim(19.0)
        # The planner: frozen, then resumed (same process).
        os.kill(run.pids["target"], signal.SIGSTOP)
        time.sleep(2.5)
        os.kill(run.pids["target"], signal.SIGCONT)
        run.wait_sim(25.0)
        # ... and killed: the restarted planner must get the latched map again.
        os.kill(run.pids["target"], signal.SIGKILL)
        run.wait_sim(30.0)
        # The sensors: frozen (a hung process, not a dead one), then resumed.
        sensors = restarted_pid(out, "sensors")
        os.kill(sensors, signal.SIGSTOP)
        time.sleep(2.0)
        os.kill(sensors, signal.SIGCONT)
        code, stdout, stderr = run.finish()
        # Every service was restarted and ended well: the run as a whole succeeded.
        self.assertEqual(code, 0, stderr)
        for role in ("sensors", "avoidance", "target"):
            self.assertIn("%s restarted" % role, stderr)
        check_sample_counts(self, out, ["sensors", "avoidance", "target"])
        seq = stages(out)
        lost, back = gap_start(out, "sensors_proximity.csv", 6.0)
        blind = first_after(seq, lost, "blind_hold")
        print("sensors lost at %.2f s: blind_hold after %.3f s" % (lost, blind - lost))
        self.assertLessEqual(blind - lost, LEASE_S + 0.1)
        lost, back = gap_start(out, "avoidance_command.csv", 12.0)
        blind = first_after(seq, lost, "blind_hold")
        print("avoidance lost at %.2f s: blind_hold after %.3f s" % (lost, blind - lost))
        self.assertLessEqual(blind - lost, LEASE_S + 0.1)
        lost, back = gap_start(out, "target_state.csv", 18.0)
        predict = first_after(seq, lost, "predict")
        print("target frozen at %.2f s: predict after %.3f s" % (lost, predict - lost))
        self.assertLessEqual(predict - lost, LEASE_S + 0.1)
        lost, back = gap_start(out, "sensors_proximity.csv", 29.0)
        blind = first_after(seq, lost, "blind_hold")
        print("sensors frozen at %.2f s: blind_hold after %.3f s" % (lost, blind - lost))
        self.assertLessEqual(blind - lost, LEASE_S + 0.1)
        with open(os.path.join(out, "logs", "target.log")) as f:
            self.assertEqual(f.read().count("RRT-Connect (seed"), 2,
                             "the restarted planner did not plan on the latched map")
        m = harness.metrics(out)
        print("metrics:", {k: m[k] for k in ("collisions", "min_clearance_m", "distance_peak_m")})
        self.assertEqual(m["collisions"], 0)
        self.assertEqual(seq[-1][1], "follow")

    def controller_fault(self, name, fault, restart_delay=None):
        """Realtime scenario 1 (sine) at 1.5 m; `fault(run)` at t = 8 s. Returns (exit status,
        stderr, run directory, vehicle rows after the fault, events)."""
        work = harness.scratch(name)
        out = os.path.join(work, "run")
        run = RealtimeRun(scenario(work, "scenario1_sine", 16.0), out,
                          restart_delay=restart_delay)
        run.wait_sim(8.0)
        fault(run)
        code, stdout, stderr = run.finish()
        after = [r for r in table(out, "vehicle_state.csv") if float(r["time_s"]) >= 8.0]
        events = [(float(r["time_s"]), r["kind"], r["text"]) for r in table(out, "sim_events.csv")]
        return code, stdout + stderr, out, after, events

    def test_controller_killed_and_restarted_at_once_recovers_in_the_air(self):
        def kill(run):
            os.kill(run.pids["controller"], signal.SIGKILL)
        # The default restart delay (0 s): the new controller is back within the motor timeout.
        code, output, out, after, events = self.controller_fault("kill-controller", kill)
        self.assertEqual(code, 0, output)
        self.assertIn("controller restarted", output)
        z0 = float(after[0]["z_m"])
        low = min(float(r["z_m"]) for r in after)
        worst_tilt = max(abs(float(r["roll_rad"])) + abs(float(r["pitch_rad"])) for r in after)
        kinds = [k for _, k, _ in events]
        print("controller killed at z = %.3f m: lowest %.3f m, altitude lost %.3f m, worst "
              "|roll| + |pitch| %.3f rad; events %s" % (z0, low, z0 - low, worst_tilt, kinds))
        m = harness.metrics(out)
        print("command gap max %.3f s, stale command ticks %d" %
              (m["command_gap_max_s"], m["stale_command_ticks"]))
        self.assertGreater(low, 0.5, "the vehicle fell towards the ground")
        self.assertNotIn("touchdown", kinds)
        self.assertNotIn("crash", kinds)
        self.assertEqual(m["crashes"], 0)
        self.assertEqual(m["verdict"], "ok")
        self.assertLess(m["command_gap_max_s"], 0.5)  # within the motor timeout: never cut
        self.assertEqual(stages(out)[-1][1], "follow")

    def test_controller_restarted_too_late_crashes_and_fails_the_run(self):
        def kill(run):
            os.kill(run.pids["controller"], signal.SIGKILL)
        # 2 s: the motors hold the last command for 0.5 s, stop, and the vehicle falls 1.5 m.
        code, output, out, after, events = self.controller_fault(
            "kill-controller-late", kill, restart_delay=2)
        m = harness.metrics(out)
        crash = [(t, text) for t, k, text in events if k == "crash"]
        print("restarted after 2 s: exit status %d, crashes %d %s, verdict %s; events %s" %
              (code, m["crashes"], crash, m["verdict"], [(round(t, 2), k) for t, k, _ in events]))
        self.assertEqual(code, 3, output)
        self.assertIn("the vehicle crashed", output)
        self.assertEqual(m["crashes"], 1)
        self.assertEqual(m["verdict"], "crashed")
        self.assertEqual(m["crash_events"][0]["hit"], "ground")
        self.assertGreater(m["crash_events"][0]["speed_mps"], 2.0)
        kinds = [k for _, k, _ in events]
        self.assertLess(kinds.index("motors_cut"), kinds.index("crash"))
        # The crash ended the flight: the restarted controller's commands do not re-arm a wreck.
        self.assertNotIn("motors_armed", kinds)
        crash_s = m["crash_events"][0]["time_s"]
        self.assertTrue(all(r["motors_cut"] == "1" for r in after if float(r["time_s"]) > crash_s))
        # The ground held it: never below its feet by more than the contact's give.
        self.assertGreater(min(float(r["z_m"]) for r in after), -0.05)

    def test_controller_stopped_for_300_ms_recovers(self):
        def freeze(run):
            os.kill(run.pids["controller"], signal.SIGSTOP)
            time.sleep(0.3)
            os.kill(run.pids["controller"], signal.SIGCONT)
        code, output, out, after, events = self.controller_fault("stop-controller", freeze)
        m = harness.metrics(out)
        z0 = float(after[0]["z_m"])
        low = min(float(r["z_m"]) for r in after)
        kinds = [k for _, k, _ in events]
        print("controller stopped 0.3 s at z = %.3f m: lowest %.3f m; command gap max %.3f s, "
              "stale ticks %d; events %s" % (z0, low, m["command_gap_max_s"],
                                             m["stale_command_ticks"], kinds))
        self.assertEqual(code, 0, output)
        self.assertNotIn("motors_cut", kinds)
        self.assertEqual(m["crashes"], 0)
        self.assertGreater(low, 1.0)
        self.assertGreaterEqual(m["command_gap_max_s"], 0.25)  # the freeze shows in the metric
        self.assertGreater(m["stale_command_ticks"], 0)

    def test_the_land_stage_ends_on_the_ground_with_the_motors_idle(self):
        # The target frozen from 5 s: predict 1 s, hold 1 s, then land from 1.5 m at 0.4 m/s
        # (down by about 11.5 s). Resumed at 15.8 s, so that it can end the run with the others.
        work = harness.scratch("land")
        out = os.path.join(work, "run")
        s = harness.derived_scenario("scenario1_sine", os.path.join(work, "s.yaml"), [
            ("mode: lockstep", "mode: realtime"), ("duration_s: 30.0", "duration_s: 16.5"),
            ("  max_tilt: 0.6", "  max_tilt: 0.6\n  hold: 1.0")])
        run = RealtimeRun(s, out)
        run.wait_sim(5.0)
        os.kill(run.pids["target"], signal.SIGSTOP)
        run.wait_sim(15.8)
        os.kill(run.pids["target"], signal.SIGCONT)
        code, stdout, stderr = run.finish()
        self.assertEqual(code, 0, stderr)
        landed = [(float(r["time_s"]), r["reason"]) for r in table(out, "control_status.csv")
                  if r["reason"] == "landed"]
        self.assertTrue(landed, "the controller never said landed")
        t0 = landed[0][0]
        window = lambda rows: [r for r in rows if t0 + 1.0 <= float(r["time_s"]) <= 15.5]
        state = window(table(out, "vehicle_state.csv"))
        motors = window(table(out, "control_motors.csv"))
        events = [(float(r["time_s"]), r["kind"], r["text"]) for r in table(out, "sim_events.csv")]
        print("landed at %.2f s; z then %.4f-%.4f m; events %s" % (
            t0, min(float(r["z_m"]) for r in state), max(float(r["z_m"]) for r in state),
            [(round(t, 2), k, x) for t, k, x in events]))
        self.assertLess(t0, 13.0)
        for r in state:
            self.assertAlmostEqual(float(r["z_m"]), 0.05, delta=0.002)  # on its feet
        for r in motors:
            self.assertEqual([float(r["thrust%d_n" % i]) for i in range(4)], [0.0] * 4)
        self.assertIn("touchdown", [k for _, k, _ in events])
        self.assertEqual(harness.metrics(out)["crashes"], 0)

    def test_lockstep_fails_loudly_naming_a_missing_service(self):
        work = harness.scratch("lockstep-missing")
        out = os.path.join(work, "run")
        s = harness.derived_scenario("scenario1_sine", os.path.join(work, "s.yaml"),
                                     [("settle_s: 5.0", "settle_s: 5.0\n  step_timeout_s: 2.0")])
        p = subprocess.Popen([harness.RUN_SH, s, "--out", out, "--domain", str(harness.domain()),
                              "--no-build"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
        pids = {}
        while len(pids) < 4:
            line = p.stdout.readline()
            if not line:
                break
            m = re.match(r"\s+(\w+): \S+ \(pid (\d+)\)", line)
            if m:
                pids[m.group(1)] = int(m.group(2))
        deadline = time.time() + 60
        while progress_time(out) < 3.0:
            if time.time() > deadline or p.poll() is not None:
                os.killpg(p.pid, signal.SIGKILL)
                raise AssertionError("the lockstep run never reached 3 s")
            time.sleep(0.01)
        os.kill(pids["target"], signal.SIGSTOP)  # silent, not dead: only the timeout sees it
        start = time.time()
        stdout, stderr = p.communicate(timeout=60)
        try:
            os.kill(pids["target"], signal.SIGKILL)  # run.sh should have done it already
        except ProcessLookupError:
            pass
        self.assertNotEqual(p.returncode, 0)
        self.assertLess(time.time() - start, 20)
        with open(os.path.join(out, "logs", "dynamics.log")) as f:
            log = f.read()
        self.assertIn("not answered within", log)
        self.assertIn("target (uav_target_scripted)", log)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
