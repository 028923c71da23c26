"""Many hosts: deploy/run.sh --hosts spreads the services over network namespaces joined by veth
links to a bridge (deploy/hosts.sh), discovering each other through a Fast DDS discovery server
and exchanging data over UDP on the links.

- Lockstep: scenario 3 over three hosts records the same bytes as on one host; no multicast
  leaves or reaches any host (iptables counters), every host with a service spoke to the
  discovery server, and the data crossed the links.
- Realtime with 10 % of the packets dropped at random on the companion's link (iptables
  statistic, each way): the drops are counted, nothing crashes, the vehicle still follows, the
  command the rotors hold stays fresh (the QoS heartbeat of deploy/qos/profiles.xml) and the
  motors never time out; the failsafe stages the controller went through are printed and checked
  for what a stage may be (never land: the link does not lose the target for seconds).
- Realtime with that loss and, mid-run, the person's host cut off for 1.5 s (deploy/hosts.sh
  cut: every packet of its link dropped): the controller's failsafe acts (predict, then hold),
  follows again once the person's samples return, and nothing crashes or lands.
- Nothing is left behind: after the runs above, after a run interrupted as Ctrl-C does, and
  after a run whose service fails, no namespace of the run and no process of it remain.
- A bad placement is refused before anything starts, naming the value; without the
  capabilities to make namespaces the error says so; a malformed ROS_DISCOVERY_SERVER stops a
  service naming it."""
import csv
import filecmp
import json
import os
import re
import signal
import subprocess
import sys
import time
import unittest

import harness

HOSTS_SH = os.path.join(harness.ROOT, "deploy", "hosts.sh")
PLACEMENT = ("sim=dynamics,sensors,target,recorder companion=controller,avoidance,detector "
             "ground=")
# The person (the target service) on a host of its own, whose link can be cut mid-run.
PLACEMENT_PERSON = ("sim=dynamics,sensors,recorder companion=controller,avoidance,detector "
                    "person=target")
SCENARIO3 = os.path.join(harness.SCENARIOS, "scenario3_heuristics.yaml")


def csvs(d):
    return sorted(f for f in os.listdir(d) if f.endswith(".csv"))


def network(out):
    with open(os.path.join(out, "network.json")) as f:
        return {h["host"]: h for h in json.load(f)["hosts"]}


def namespace_set(stdout):
    """The namespace set of a run, from run.sh's "host NAME: ADDRESS, namespace SET-NAME"."""
    m = re.search(r"host (\w+): [0-9.]+, namespace (uav-[a-z0-9]+-[a-z0-9]+)-\1", stdout)
    return m.group(2) if m else None


def sim_time(out):
    """The simulated time of a running run, from its progress file ("sim T s of D s, ..."), else
    None."""
    try:
        with open(os.path.join(out, "progress")) as f:
            m = re.match(r"sim ([0-9.]+) s", f.read())
    except OSError:
        return None
    return float(m.group(1)) if m else None


def namespaces():
    p = subprocess.run(["ip", "netns", "list"], stdout=subprocess.PIPE, text=True, check=True)
    return [line.split()[0] for line in p.stdout.splitlines() if line.strip()]


def processes_of(out):
    """Pids of the processes whose command line names the run directory `out`."""
    pids = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open("/proc/%s/cmdline" % pid, "rb") as f:
                if out.encode() in f.read():
                    pids.append(int(pid))
        except OSError:
            pass
    return pids


def start(out, *extra):
    """run.sh on scenario 3 in the background, its own session; returns the process and what it
    printed up to the line that starts the dynamics (the namespaces are up by then)."""
    proc = subprocess.Popen(
        [harness.RUN_SH, SCENARIO3, "--out", out, "--domain", str(harness.domain()), "--bin",
         harness.BIN, "--no-build", "--no-figures", *extra], stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True)
    seen = ""
    while "dynamics:" not in seen:
        line = proc.stdout.readline()
        if not line:
            break
        seen += line
    return proc, seen


class Hosts(unittest.TestCase):
    def setUp(self):
        if os.geteuid() != 0:
            self.skipTest("network namespaces need root")
        self.work = harness.scratch("hosts")

    def assertLeftNothing(self, stdout, out):
        net = namespace_set(stdout)
        self.assertIsNotNone(net, "run.sh named no host namespaces:\n" + stdout)
        left = [ns for ns in namespaces() if ns == net or ns.startswith(net + "-")]
        self.assertEqual(left, [], "namespaces left behind")
        ds = re.search(r"discovery server: .* \(pid (\d+)\)", stdout)
        self.assertIsNotNone(ds, stdout)
        self.assertFalse(harness.alive(int(ds.group(1))), "the discovery server is still running")
        for pid in re.findall(r"\(pid (\d+)\)", stdout):
            self.assertFalse(harness.alive(int(pid)), "process %s is still running" % pid)
        self.assertEqual(processes_of(out), [], "processes of the run are still running")

    def test_lockstep_over_three_hosts_records_what_one_host_records(self):
        one, three = os.path.join(self.work, "one"), os.path.join(self.work, "three")
        start = time.time()
        harness.run(SCENARIO3, one, "--duration", "12", "--no-figures")
        t_one = time.time() - start
        start = time.time()
        p = harness.run(SCENARIO3, three, "--duration", "12", "--no-figures", "--hosts",
                        PLACEMENT)
        t_three = time.time() - start
        print("scenario 3, 12 s: one host %.1f s (real-time factor %.1f), three hosts %.1f s "
              "(%.1f)" % (t_one, harness.metrics(one)["real_time_factor"], t_three,
                          harness.metrics(three)["real_time_factor"]))
        for role, host in (("dynamics", "sim"), ("recorder", "sim"), ("controller", "companion"),
                           ("avoidance", "companion")):
            self.assertRegex(p.stdout, r"%s: \S+ \(pid \d+\) on %s" % (role, host))
        self.assertIn("discovery server: fastdds discovery on sim, 10.77.0.1:11811", p.stdout)
        # Byte for byte, every CSV.
        self.assertEqual(csvs(one), csvs(three))
        self.assertIn("vehicle_state.csv", csvs(one))
        for f in csvs(one):
            self.assertTrue(filecmp.cmp(os.path.join(one, f), os.path.join(three, f),
                                        shallow=False),
                            "%s differs between one host and three" % f)
        self.assertEqual(harness.metrics(three)["samples_lost_total"], 0)
        # Discovery went through the server, with no multicast anywhere; the data over the links.
        hosts = network(three)
        print("network:", {h: {k: v[k] for k in ("roles", "multicast_out", "multicast_in",
                                                 "to_server", "rx_packets", "tx_packets")}
                           for h, v in hosts.items()})
        self.assertEqual(sorted(hosts), ["companion", "ground", "sim"])
        self.assertEqual(hosts["sim"]["address"], "10.77.0.1")
        self.assertEqual(sorted(hosts["companion"]["roles"]), ["avoidance", "controller"])
        self.assertEqual(hosts["ground"]["roles"], [])
        for h, v in hosts.items():
            self.assertEqual(v["multicast_out"], 0, "%s sent multicast" % h)
            self.assertEqual(v["multicast_in"], 0, "%s received multicast" % h)
        for h in ("sim", "companion"):
            self.assertGreater(hosts[h]["to_server"], 0, "%s never spoke to the server" % h)
        # Each tick crosses the link both ways (the state out, the command back).
        self.assertGreater(hosts["companion"]["rx_packets"], 1200)
        self.assertGreater(hosts["companion"]["tx_packets"], 1200)
        self.assertLess(hosts["ground"]["tx_packets"], 10)
        self.assertLeftNothing(p.stdout, three)

    def test_realtime_with_loss_on_the_companion_link(self):
        out = os.path.join(self.work, "lossy")
        start = time.time()
        p = harness.run(SCENARIO3, out, "--duration", "25", "--set", "run.mode=realtime",
                        "--no-figures", "--hosts", PLACEMENT, "--loss", "companion=0.1")
        wall = time.time() - start
        m = harness.metrics(out)
        hosts = network(out)
        companion = hosts["companion"]
        # The loss was real: about a tenth of what reached the link and of what left for it.
        share_in = companion["dropped_in"] / companion["rx_packets"]
        share_out = companion["dropped_out"] / (companion["tx_packets"] +
                                                companion["dropped_out"])
        # The age of the command the rotors held, per tick after settling (ticks).
        ages = sorted(int(r["tick"]) - int(r["command_tick"])
                      for r in harness.rows(out, "vehicle_state.csv")
                      if int(r["tick"]) >= 500 and int(r["command_tick"]) >= 0)
        p99 = ages[int(len(ages) * 0.99)]
        stages = [(float(r["time_s"]), r["stage"], r["reason"])
                  for r in harness.rows(out, "control_status.csv")]
        changes = [s for i, s in enumerate(stages) if i == 0 or s[1] != stages[i - 1][1]]
        ticks = {}
        for _, stage, _ in stages:
            ticks[stage] = ticks.get(stage, 0) + 1
        events = [r["kind"] for r in harness.rows(out, "sim_events.csv")]
        print("realtime, 25 s, 10 %% loss on the companion link (%.1f s): dropped in %d of %d "
              "(%.3f), out %d of %d (%.3f)" % (
                  wall, companion["dropped_in"], companion["rx_packets"], share_in,
                  companion["dropped_out"], companion["tx_packets"] + companion["dropped_out"],
                  share_out))
        print("metrics:", {k: m[k] for k in (
            "verdict", "crashes", "collisions", "distance_rms_error_m", "distance_peak_m",
            "min_clearance_m", "command_gap_max_s", "stale_command_ticks")})
        print("command age [ticks]: median %d, 99th percentile %d, largest %d; controller ticks "
              "%d of %d" % (ages[len(ages) // 2], p99, ages[-1], len(stages), m["steps"]))
        print("failsafe stages (ticks):", ticks, "changes:", changes[:12])
        print("events:", events)
        self.assertTrue(0.05 < share_in < 0.15, share_in)
        self.assertTrue(0.05 < share_out < 0.15, share_out)
        for h, v in hosts.items():
            self.assertEqual(v["multicast_out"], 0, "%s sent multicast" % h)
        # Nothing crashed: no service, no vehicle.
        self.assertEqual(m["verdict"], "ok")
        self.assertEqual(m["crashes"], 0)
        self.assertEqual(m["collisions"], 0)
        self.assertNotIn("crash", events)
        # It still followed and avoided (measured: RMS 0.034-0.093 m, peak 1.35-1.57 m,
        # clearance 0.22 m; the same bounds as scenario 3's other tests).
        self.assertLessEqual(m["distance_rms_error_m"], 0.15)
        self.assertLessEqual(m["distance_peak_m"], 1.8)
        self.assertGreater(m["min_clearance_m"], 0.1)
        # Repairs are prompt (heartbeats every 10 ms, answered at once): measured a 99th
        # percentile of 4-6 ticks; with the 50 ms heartbeat of before, 19, and the vehicle flipped
        # in one run of two. The motors never ran out of command (motor timeout 0.5 s).
        self.assertLessEqual(p99, 10)
        self.assertLess(m["command_gap_max_s"], 0.5)
        self.assertNotIn("motors_cut", events)
        # The failsafe: what the link costs stays inside its timeouts (0.25 s), so it mostly does
        # not need to act; where it did (a starved process on a loaded machine: predict), each
        # stage says why, it never went as far as landing, and following resumed.
        for _, stage, reason in stages:
            self.assertIn(stage, ("wait", "blind_hold", "follow", "predict", "hold"))
            if stage != "follow":
                self.assertNotEqual(reason, "", stage)
        self.assertEqual(stages[-1][1], "follow")
        self.assertGreater(ticks["follow"], 0.9 * len(stages))
        self.assertLeftNothing(p.stdout, out)

    def test_realtime_failsafe_when_the_person_host_is_cut_off(self):
        # GIVEN scenario 3 in realtime over three hosts, the person's service alone on its host,
        # 10 % loss each way on the companion link for the whole run
        out = os.path.join(self.work, "outage")
        cut_at, cut_s = 10.0, 1.5
        proc, seen = start(out, "--duration", "20", "--set", "run.mode=realtime", "--hosts",
                           PLACEMENT_PERSON, "--loss", "companion=0.1")
        try:
            net = namespace_set(seen)
            self.assertIsNotNone(net, seen)
            self.assertRegex(seen, r"target: \S+ \(pid \d+\) on person")
            # WHEN, at about t = 10 s of the flight, the person's link drops every packet for
            # 1.5 s, then carries them again
            deadline = time.time() + 90
            while time.time() < deadline and (sim_time(out) or 0.0) < cut_at:
                time.sleep(0.02)
            t_cut = sim_time(out)
            self.assertIsNotNone(t_cut, "the run never started flying")
            cut = subprocess.run([HOSTS_SH, "cut", net, "person", str(cut_s)],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 timeout=60)
            t_mend = sim_time(out)
            self.assertEqual(cut.returncode, 0, cut.stderr)
            rest, err = proc.communicate(timeout=120)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
        self.assertEqual(proc.returncode, 0, seen + rest + err)
        m = harness.metrics(out)
        person = network(out)["person"]
        companion = network(out)["companion"]
        stages = [(int(r["tick"]), float(r["time_s"]), r["stage"], r["reason"])
                  for r in harness.rows(out, "control_status.csv")]
        # The stretches of one stage: (stage, first time, last time, reason).
        runs = []
        for _, t, stage, reason in stages:
            if runs and runs[-1][0] == stage:
                runs[-1][2] = t
            else:
                runs.append([stage, t, t, reason])
        after = [r for r in runs if r[1] >= t_cut - 0.5]
        events = [r["kind"] for r in harness.rows(out, "sim_events.csv")]
        vehicle = {int(r["tick"]): r for r in harness.rows(out, "vehicle_state.csv")}
        target = {int(r["tick"]): r for r in harness.rows(out, "target_state.csv")}
        lowest = min(float(r["z_m"]) for k, r in vehicle.items() if float(r["time_s"]) >= 5.0)
        # The follow error once following resumed after the cut: distance to the person against
        # follow_distance (1.2 m), on the ticks both were recorded.
        resumed = next((r[1] for r in after if r[0] == "follow" and r[1] > t_cut), None)
        self.assertIsNotNone(resumed, "never followed again after the cut: %s" % after)
        errors = []
        for k, v in vehicle.items():
            if float(v["time_s"]) >= resumed and k in target:
                d = ((float(v["x_m"]) - float(target[k]["x_m"])) ** 2 +
                     (float(v["y_m"]) - float(target[k]["y_m"])) ** 2) ** 0.5
                errors.append(d - 1.2)
        rms = (sum(e * e for e in errors) / len(errors)) ** 0.5
        peak = max(abs(e) for e in errors)
        print("cut of the person's link at sim %.2f s, mended at %.2f s: dropped in %d, out %d; "
              "companion loss in %d of %d, out %d" % (
                  t_cut, t_mend, person["cut_in"], person["cut_out"], companion["dropped_in"],
                  companion["rx_packets"], companion["dropped_out"]))
        print("failsafe stretches from the cut on (stage, from, to, reason):",
              [(s, round(a, 2), round(b, 2), why) for s, a, b, why in after])
        print("following again at %.2f s; after it: distance error RMS %.3f m, peak %.3f m over "
              "%d ticks; lowest altitude after settling %.2f m" % (resumed, rms, peak, len(errors),
                                                                  lowest))
        print("metrics:", {k: m[k] for k in (
            "verdict", "crashes", "collisions", "distance_rms_error_m", "distance_peak_m",
            "min_clearance_m", "command_gap_max_s")})
        print("events:", events)
        # THEN the cut was real: the person's link dropped what came to it (the clock of every
        # tick), while the companion's kept losing its tenth. What the person's host sends while
        # cut off depends on the moment: it steps only on the clock it no longer gets, and sends
        # only the repairs of what was in flight at the cut (3 packets in one run, 607 in another).
        self.assertGreater(person["cut_in"], 50)
        self.assertGreater(person["cut_out"], 0)
        self.assertGreater(companion["dropped_in"], 0)
        self.assertGreater(companion["dropped_out"], 0)
        self.assertLess(t_mend - t_cut, cut_s + 1.0)
        # the controller lost the target and said so: predict, during the cut, then back to
        # follow (hold in between when the person's samples stayed away past 1.25 s)
        kinds = [r[0] for r in after]
        self.assertIn("predict", kinds)
        first_predict = next(r for r in after if r[0] == "predict" and r[1] >= t_cut)
        self.assertEqual(first_predict[3], "target/state is late (target lost)")
        self.assertGreaterEqual(first_predict[1], t_cut)
        self.assertLess(first_predict[1], t_cut + 1.0)
        for stage, _, _, reason in after:
            self.assertIn(stage, ("follow", "predict", "hold"), after)
        lost = sum(b - a for s, a, b, _ in after if s != "follow")
        self.assertGreater(lost, 0.5 * cut_s)
        self.assertLess(lost, cut_s + 2.0)
        self.assertEqual(runs[-1][0], "follow")
        self.assertLess(resumed, t_mend + 1.0)
        # nothing crashed, the motors never ran out of command, the vehicle stayed up
        self.assertEqual(m["verdict"], "ok")
        self.assertEqual(m["crashes"], 0)
        self.assertEqual(m["collisions"], 0)
        self.assertNotIn("crash", events)
        self.assertNotIn("motors_cut", events)
        self.assertNotIn("land", [r[0] for r in runs])
        self.assertGreater(lowest, 1.0)
        self.assertGreater(m["min_clearance_m"], 0.1)
        # and it caught up with the person again (measured from following on: RMS 0.15-0.16 m,
        # peak 0.43-0.48 m, the person having walked on while the vehicle held)
        self.assertLess(rms, 0.3)
        self.assertLess(peak, 0.8)
        self.assertLeftNothing(seen + rest, out)

    def test_an_interrupted_run_leaves_nothing(self):
        out = os.path.join(self.work, "interrupted")
        proc, seen = start(out, "--duration", "600", "--hosts", PLACEMENT)
        try:
            deadline = time.time() + 60
            while time.time() < deadline and not os.path.exists(os.path.join(out, "progress")):
                time.sleep(0.1)
            time.sleep(1.0)
            net = namespace_set(seen)
            self.assertIsNotNone(net, seen)
            self.assertIn(net + "-companion", namespaces())
            # As Ctrl-C does: SIGINT to the whole foreground process group.
            os.killpg(proc.pid, signal.SIGINT)
            rest, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGKILL)
        self.assertEqual(proc.returncode, 130, err)
        self.assertIn("interrupted", err)
        self.assertLeftNothing(seen + rest, out)

    def test_a_failed_run_leaves_nothing(self):
        out = os.path.join(self.work, "failed")
        p = harness.run(SCENARIO3, out, "--duration", "12", "--no-figures", "--hosts", PLACEMENT,
                        "--swap", "controller=/bin/false", check=False)
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("controller (false) failed", p.stderr)
        self.assertLeftNothing(p.stdout, out)

    def test_a_bad_placement_is_refused_naming_it(self):
        out = os.path.join(self.work, "refused")
        cases = [
            (["--hosts", "sim=dynamics companion=controler"], "no role 'controler'"),
            (["--hosts", "sim=dynamics,controller companion=controller"],
             "role 'controller' is placed on sim and on companion"),
            (["--hosts", "Sim=dynamics"], "host 'Sim'"),
            (["--hosts", "sim=dynamics sim=recorder"], "host 'sim' is named twice"),
            (["--hosts", "sim"], "'sim' is not HOST=ROLE"),
            (["--hosts", ""], "names no host"),
            (["--hosts", PLACEMENT, "--composed"], "--hosts and --composed"),
            (["--hosts", PLACEMENT, "--secure"], "--hosts and --secure"),
            (["--hosts", PLACEMENT, "--view"], "--hosts and --view"),
            (["--hosts", PLACEMENT, "--loss", "nowhere=0.1"], "--loss nowhere=0.1"),
            (["--hosts", PLACEMENT, "--loss", "companion=1.5"], "0 < P < 1"),
            (["--loss", "companion=0.1"], "only with --hosts"),
            (["--hosts", PLACEMENT, "--set", "run.composed=true"], "run.composed: true"),
        ]
        for args, message in cases:
            p = harness.run(SCENARIO3, out, *args, check=False)
            self.assertEqual(p.returncode, 2, "%s: %s" % (args, p.stderr))
            self.assertIn(message, p.stderr, args)
            self.assertNotIn("discovery server:", p.stdout, args)
        # Without CAP_NET_ADMIN and CAP_SYS_ADMIN (root, with them dropped from the bounding set).
        p = subprocess.run(["setpriv", "--bounding-set", "-net_admin,-sys_admin", harness.RUN_SH,
                            SCENARIO3, "--out", out, "--bin", harness.BIN, "--no-build",
                            "--domain", str(harness.domain()), "--hosts", PLACEMENT],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN", p.stderr)
        p = subprocess.run(["setpriv", "--bounding-set", "-net_admin,-sys_admin", HOSTS_SH, "up",
                            "uav-%d-refused" % os.getpid(), "sim"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("needs root", p.stderr)
        # hosts.sh names what it refuses.
        for args, message in ((["up", "bad id", "sim"], "ID 'bad id'"),
                              (["up", "uav-1-x", "a", "a"], "host 'a' named twice"),
                              (["loss", "uav-%d-none" % os.getpid(), "sim", "0.1"],
                               "no host 'sim'")):
            p = subprocess.run([HOSTS_SH] + args, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, timeout=60)
            self.assertEqual(p.returncode, 2, args)
            self.assertIn(message, p.stderr, args)
        # A discovery server address Fast DDS would take as none is refused by every service.
        for value, message in (("10.77.0.1:99999", "'99999' is not a UDP port"),
                               (";", "no server")):
            env = dict(os.environ, ROS_DISCOVERY_SERVER=value)
            p = subprocess.run([os.path.join(harness.BIN, "uav_controller"), "--scenario",
                                SCENARIO3, "--domain", str(harness.domain())], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               timeout=60)
            self.assertEqual(p.returncode, 1, p.stderr)
            self.assertIn("uav_controller: error: ROS_DISCOVERY_SERVER=%s: %s" % (value, message),
                          p.stderr)
        p = subprocess.run([HOSTS_SH, "--help"], stdout=subprocess.PIPE, text=True, timeout=60)
        self.assertEqual(p.returncode, 0)
        self.assertIn("usage: deploy/hosts.sh COMMAND", p.stdout)
        self.assertIn("  up ID HOST...", p.stdout)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
