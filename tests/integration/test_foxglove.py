"""The viewer's Foxglove WebSocket server, with the protocol's own client: foxglove_client.mjs runs
FoxgloveClient of @foxglove/ws-protocol 0.8 over `ws` in Node (the packages are installed with
npm into the build tree on first use; the test is skipped when npm cannot reach its registry).

A realtime flight of scenario 3 (obstacles, the planner), 14 s: uav_viewer starts first on
--port 0 --foxglove-port 0 and prints both addresses; the client connects, subscribes to
vehicle/state, viewer/scene and viewer/tf, then the run flies. Checks:
  - serverInfo has the capability "time"; advertise names every topic of the topic table with
    encoding cdr, its IDL type as schemaName, schemaEncoding omgidl and the IDL text, and
    viewer/scene (foxglove.SceneUpdate) and viewer/tf (foxglove.FrameTransform) in JSON with
    Foxglove's JSON schemas;
  - every vehicle/state sample, decoded from its CDR by the script, equals the row of
    vehicle_state.csv of its tick (tick, time, position, velocity, attitude: bit for bit), its
    log time is its simulation time, and most ticks of the flight arrived;
  - every scene message is valid for the advertised schema; the vehicle and the person are where
    vehicle_state.csv and target_state.csv put them at their ticks, the eight beams run from the
    vehicle as far as their ranges, some hit an obstacle, the setpoint is drawn; the world
    update has the scenario's ten obstacles (shape, place, size, yaw) and the planned path;
  - the server's time follows the simulation clock to the end; the transforms name world and
    vehicle; the viewer exits 0 after the run, closing the connection.
Then deploy/run.sh --view prints the Foxglove address, and a lockstep run with the viewer beside
it records the same vehicle_state.csv, byte for byte, as one without: the viewer changes no
result."""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time
import unittest

import harness
from test_viewer import kill_group, read_line, start, wait_for

VIEWER = os.path.join(harness.BIN, "uav_viewer")
CLIENT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "foxglove_client.mjs")
# The npm packages, beside the build tree's bin/ (installed once, kept between runs).
NODE_DIR = harness.node_dir("foxglove")
PACKAGES = ["@foxglove/ws-protocol@0.8", "ws@8"]


def text(path):
    with open(path) as f:
        return f.read()






def invalid(schema, value, at="$"):
    """The part of JSON Schema Foxglove's schemas use (type, properties, required, items, oneOf
    of consts, minimum, maximum): None when `value` is valid, else where it is not."""
    if "oneOf" in schema:
        if any("const" in o and o["const"] == value and type(o["const"]) is type(value)
               for o in schema["oneOf"]):
            return None
        return "%s: none of oneOf matches %r" % (at, value)
    t = schema.get("type")
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if t == "object":
        if not isinstance(value, dict):
            return at + ": not an object"
        for key in schema.get("required", []):
            if key not in value:
                return "%s: no %s" % (at, key)
        for key, sub in schema.get("properties", {}).items():
            if key in value:
                why = invalid(sub, value[key], at + "." + key)
                if why:
                    return why
    elif t == "array":
        if not isinstance(value, list):
            return at + ": not an array"
        for i, v in enumerate(value):
            why = invalid(schema["items"], v, "%s[%d]" % (at, i))
            if why:
                return why
    elif t == "number" and not number:
        return at + ": not a number"
    elif t == "integer" and not (isinstance(value, int) and not isinstance(value, bool)):
        return at + ": not an integer"
    elif t == "string" and not isinstance(value, str):
        return at + ": not a string"
    elif t == "boolean" and not isinstance(value, bool):
        return at + ": not a boolean"
    if number and "minimum" in schema and value < schema["minimum"]:
        return at + ": below its minimum"
    if number and "maximum" in schema and value > schema["maximum"]:
        return at + ": above its maximum"
    return None


def scenario_obstacles(path):
    """The obstacles of a scenario whose world lists them one flow mapping a line, as
    deploy/scenarios/scenario3_heuristics.yaml does."""
    out = []
    for line in text(path).splitlines():
        m = re.match(r"\s*- \{(type: .*)\}\s*$", line)
        if not m:
            continue
        fields = {}
        for key, value in re.findall(r"(\w+): (\[[^\]]*\]|[^,]+)", m.group(1)):
            fields[key] = value.strip() if key == "type" else json.loads(value)
        out.append(fields)
    return out


def entity(update, entity_id):
    for e in update["entities"]:
        if e["id"] == entity_id:
            return e
    return None


def meta(e, key):
    for kv in e["metadata"]:
        if kv["key"] == key:
            return kv["value"]
    return None


def position(primitive):
    p = primitive["pose"]["position"]
    return (p["x"], p["y"], p["z"])


class Foxglove(unittest.TestCase):
    def setUp(self):
        if not os.access(VIEWER, os.X_OK):
            self.fail("%s is not an executable: build the tree first (uav_viewer)" % VIEWER)

    def test_a_live_run_in_foxglove(self):
        if shutil.which("node") is None:
            self.fail("node is not installed: deploy/install-deps.sh --tests installs nodejs and "
                      "npm")
        harness.ensure_npm_packages(self, NODE_DIR, PACKAGES)
        out = harness.scratch("foxglove")
        run_dir = os.path.join(out, "run")
        scenario = harness.derived_scenario(
            "scenario3_heuristics", os.path.join(out, "scenario3_realtime.yaml"),
            [("mode: lockstep", "mode: realtime"), ("duration_s: 40.0", "duration_s: 14.0")])
        domain = str(harness.domain())
        viewer = client = late = run = None
        viewer_err = open(os.path.join(out, "viewer.log"), "w")
        client_path = os.path.join(out, "client.jsonl")
        client_out = open(client_path, "w")
        late_path = os.path.join(out, "late.jsonl")
        late_out = open(late_path, "w")
        client_err = open(os.path.join(out, "client.log"), "w")
        run_log = open(os.path.join(out, "run.log"), "w")
        t0 = time.monotonic()
        try:
            viewer = start([VIEWER, "--scenario", scenario, "--domain", domain, "--out", out,
                            "--port", "0", "--foxglove-port", "0"],
                           stdout=subprocess.PIPE, stderr=viewer_err)
            page = read_line(viewer.stdout, 15)
            self.assertIsNotNone(page, "uav_viewer printed no URL within 15 s")
            self.assertRegex(page, r"^viewer: http://127\.0\.0\.1:\d+/$")
            line = read_line(viewer.stdout, 5)
            self.assertIsNotNone(line, "uav_viewer printed no Foxglove URL")
            m = re.fullmatch(r"foxglove: (ws://127\.0\.0\.1:(\d+))", line)
            self.assertIsNotNone(m, "unexpected second line: %r" % line)
            url = m.group(1)

            client = start(["node", CLIENT, "--modules", NODE_DIR, "--url", url,
                            "--topics", "*", "--timeout", "240"],
                           stdout=client_out, stderr=client_err)

            def subscribed():
                if client.poll() is not None:
                    raise AssertionError("the client exited with %s: %s" % (
                        client.returncode, text(client_err.name)))
                return '"kind":"subscribed"' in text(client_path)

            wait_for("the client to subscribe", subscribed, 30)
            run = start([harness.RUN_SH, scenario, "--out", run_dir, "--domain", domain,
                         "--bin", harness.BIN, "--no-build"],
                        stdout=run_log, stderr=subprocess.STDOUT)
            # A client that joins 2 s into the flight, after the start.
            wait_for("the run to fly", lambda: os.path.exists(os.path.join(run_dir, "progress")),
                     60)
            time.sleep(2.0)
            late = start(["node", CLIENT, "--modules", NODE_DIR, "--url", url, "--topics",
                          "sim/events,world/octomap,target/path,sim/hello", "--timeout", "240"],
                         stdout=late_out, stderr=client_err)
            run.wait(timeout=240)
            self.assertEqual(run.returncode, 0, "run.sh failed, see %s" % run_log.name)
            viewer.wait(timeout=20)
            self.assertEqual(viewer.returncode, 0, "the viewer failed, see %s" % viewer_err.name)
            client.wait(timeout=20)
            if client.returncode != 0:
                self.fail("the client failed: %s" % text(client_err.name))
            late.wait(timeout=20)
            if late.returncode != 0:
                self.fail("the late client failed: %s" % text(client_err.name))
        finally:
            for p in (client, late, run, viewer):
                kill_group(p)
            if viewer is not None and viewer.stdout:
                viewer.stdout.close()
            for f in (viewer_err, client_out, late_out, client_err, run_log):
                f.close()

        lines = [json.loads(l) for l in text(client_path).splitlines() if l.strip()]
        kinds = [l["kind"] for l in lines]
        self.assertEqual(kinds[0], "serverInfo")
        self.assertEqual(kinds[-1], "closed", "the server did not close the connection")
        info = lines[0]
        self.assertIn("time", info["capabilities"])
        self.assertEqual(info["name"], "uav_viewer")

        # Every topic of the table the run writes, under the recorder's MCAP schemas, and no
        # other: what is advertised is sent (each at least once, counted by the client).
        channels = {c["topic"]: c for l in lines if l["kind"] == "advertise"
                    for c in l["channels"]}
        topics = subprocess.run([os.path.join(harness.BIN, "uav_scenario"), "topics"],
                                check=True, stdout=subprocess.PIPE, text=True).stdout
        table = [row.split("\t")[:2] for row in topics.splitlines()]
        self.assertGreater(len(table), 10)
        unwritten = {"sensors/imu", "sensors/position", "sensors/altimeter", "world/wind",
                     "vehicle/estimate", "sensors/detections", "target/estimate"}
        counts = [l for l in lines if l["kind"] == "counts"][0]["counts"]
        got = {l["topic"] for l in lines if l["kind"] == "message"} | set(counts)
        print("per topic:", counts)
        # A client that joined after the start gets what is kept for it: the map, the path, each
        # service's hello, and the newest event of each kind (the start, then the end).
        late_lines = [json.loads(l) for l in text(late_path).splitlines() if l.strip()]
        late_counts = [l for l in late_lines if l["kind"] == "counts"][0]["counts"]
        print("late joiner:", late_counts)
        self.assertEqual(late_counts.get("sim/events"), counts["sim/events"])
        self.assertEqual(late_counts.get("world/octomap"), 1)
        self.assertEqual(late_counts.get("target/path"), 1)
        self.assertGreaterEqual(late_counts.get("sim/hello", 0), 7)
        for name, type_ in table:
            if name.startswith("sim/ack/"):
                self.assertNotIn(name, channels)  # the lockstep protocol's, not the flight's
                continue
            if name in unwritten:
                self.assertNotIn(name, channels)  # scenario 3 has none of these
                continue
            self.assertIn(name, channels)
            self.assertIn(name, got, "advertised but never sent")
            c = channels[name]
            self.assertEqual((c["encoding"], c["schemaName"], c["schemaEncoding"]),
                             ("cdr", type_, "omgidl"), name)
            self.assertIn("struct %s" % type_.split("::")[-1], c["schema"])
        scene_channel, tf_channel = channels["viewer/scene"], channels["viewer/tf"]
        self.assertEqual((scene_channel["encoding"], scene_channel["schemaName"],
                          scene_channel["schemaEncoding"]),
                         ("json", "foxglove.SceneUpdate", "jsonschema"))
        self.assertEqual(tf_channel["schemaName"], "foxglove.FrameTransform")
        scene_schema = json.loads(scene_channel["schema"])
        tf_schema = json.loads(tf_channel["schema"])
        self.assertEqual(scene_schema["title"], "foxglove.SceneUpdate")

        messages = [l for l in lines if l["kind"] == "message"]
        states = [l for l in messages if l["topic"] == "vehicle/state"]
        scenes = [l["value"] for l in messages if l["topic"] == "viewer/scene"]
        transforms = [l["value"] for l in messages if l["topic"] == "viewer/tf"]

        # vehicle/state, decoded from CDR: the recorder's rows, bit for bit.
        csv = {int(r["tick"]): r for r in harness.rows(run_dir, "vehicle_state.csv")}
        columns = [("time_s", "time_s", None), ("x_m", "position_m", 0), ("y_m", "position_m", 1),
                   ("z_m", "position_m", 2), ("vx_mps", "velocity_mps", 0),
                   ("vy_mps", "velocity_mps", 1), ("vz_mps", "velocity_mps", 2),
                   ("roll_rad", "euler_rad", 0), ("pitch_rad", "euler_rad", 1),
                   ("yaw_rad", "euler_rad", 2)]
        ticks = []
        for s in states:
            v = s["value"]
            self.assertEqual(v["vehicle_id"], 1)
            self.assertEqual(v["cdr_bytes_read"], s["size"])  # the whole payload, no more
            self.assertIn(v["tick"], csv, "tick %d is not in vehicle_state.csv" % v["tick"])
            row = csv[v["tick"]]
            for column, field, i in columns:
                got = v[field] if i is None else v[field][i]
                self.assertEqual(got, float(row[column]), "tick %d %s" % (v["tick"], column))
            self.assertEqual(v["motors_cut"], row["motors_cut"] == "1")
            self.assertLessEqual(abs(int(s["log_time_ns"]) - round(v["time_s"] * 1e9)), 1)
            ticks.append(v["tick"])
        self.assertEqual(ticks, sorted(ticks))
        # Best effort over loopback: nearly every tick of the flight arrives.
        self.assertGreater(len(set(ticks)), 0.8 * len(csv),
                           "%d of %d ticks reached the client" % (len(set(ticks)), len(csv)))

        # The scene: valid for the schema, and where the run's files put things.
        self.assertGreater(len(scenes), 50)
        for u in scenes:
            self.assertIsNone(invalid(scene_schema, u))
        targets = {int(r["tick"]): r for r in harness.rows(run_dir, "target_state.csv")}
        moving = [u for u in scenes if entity(u, "vehicle")]
        self.assertGreater(len(moving), 50)
        hits = setpoints = people = 0
        for u in moving:
            vehicle = entity(u, "vehicle")
            row = csv[int(meta(vehicle, "tick"))]
            self.assertEqual(position(vehicle["cubes"][0]),
                             (float(row["x_m"]), float(row["y_m"]), float(row["z_m"])))
            self.assertEqual(len(vehicle["cylinders"]), 4)  # rotors
            person = entity(u, "person")
            if person:
                people += 1
                t = targets[int(meta(person, "tick"))]
                x, y, _ = position(person["cylinders"][0])
                self.assertEqual((x, y), (float(t["x_m"]), float(t["y_m"])))
            beams = entity(u, "beams")
            if beams:
                self.assertEqual(len(beams["lines"]), 8)
                b_row = csv.get(int(meta(beams, "tick")))
                for line, name in zip(beams["lines"], ["N", "S", "E", "W", "NE", "NW", "SE",
                                                       "SW"]):
                    self.assertEqual(line["type"], 0)
                    a, b = line["points"]
                    if b_row:  # from the vehicle of the beams' tick
                        self.assertLess(math.dist((a["x"], a["y"], a["z"]),
                                                  (float(b_row["x_m"]), float(b_row["y_m"]),
                                                   float(b_row["z_m"]))), 0.3)
                    label = meta(beams, name)
                    length = math.dist((a["x"], a["y"], a["z"]), (b["x"], b["y"], b["z"]))
                    self.assertAlmostEqual(length, float(label.split()[0]), delta=2e-3)
                    if "(hit)" in label:
                        hits += 1
            if entity(u, "setpoint"):
                setpoints += 1
        self.assertGreater(people, 20)
        self.assertGreater(hits, 0, "no beam hit an obstacle in the whole flight")
        self.assertGreater(setpoints, 20)

        # The world: the scenario's obstacles, then the planned path.
        worlds = [u for u in scenes if entity(u, "obstacle/0")]
        self.assertTrue(worlds, "no scene message with the obstacles")
        world = worlds[-1]
        obstacles = scenario_obstacles(scenario)
        self.assertEqual(len(obstacles), 10)
        self.assertEqual(len([e for e in world["entities"] if e["id"].startswith("obstacle/")]),
                         len(obstacles))
        for i, o in enumerate(obstacles):
            e = entity(world, "obstacle/%d" % i)
            self.assertEqual(meta(e, "kind"), o["type"])
            if o["type"] == "cylinder":
                c = e["cylinders"][0]
                for got, want in zip(position(c), (o["center"][0], o["center"][1],
                                                   o["height"] / 2)):
                    self.assertAlmostEqual(got, want, places=9)
                self.assertAlmostEqual(c["size"]["x"], 2 * o["radius"], places=9)
                self.assertAlmostEqual(c["size"]["z"], o["height"], places=9)
            else:
                c = e["cubes"][0]
                for got, want in zip(position(c), o["center"]):
                    self.assertAlmostEqual(got, want, places=9)
                self.assertEqual([c["size"][k] for k in "xyz"], o["size"])
                self.assertAlmostEqual(c["pose"]["orientation"]["z"], math.sin(o["yaw"] / 2),
                                       places=9)
        path = entity(world, "path")
        self.assertIsNotNone(path, "the planned path is not in the world update")
        self.assertEqual(meta(path, "planner"), "rrt_connect")
        self.assertEqual(len(path["lines"][0]["points"]),
                         len(harness.rows(run_dir, "target_path.csv")))

        # The server's clock is the run's; the vehicle's frame.
        times = [int(l["time_ns"]) for l in lines if l["kind"] == "time"]
        self.assertEqual(times, sorted(times))
        self.assertGreaterEqual(times[-1], 12e9)
        self.assertGreater(lines[-1]["times"], 100)  # about 20 a second
        self.assertTrue(transforms)
        for t in transforms:
            self.assertIsNone(invalid(tf_schema, t))
            self.assertEqual((t["parent_frame_id"], t["child_frame_id"]), ("world", "vehicle"))
        print("client: %d vehicle/state of %d ticks, %d scenes (%d beams hit), %d transforms, "
              "%d times; total %.1f s" % (len(states), len(csv), len(scenes), hits,
                                          len(transforms), lines[-1]["times"],
                                          time.monotonic() - t0))

    def test_run_sh_view_prints_it_and_changes_no_result(self):
        out = harness.scratch("foxglove-view")
        scenario = harness.derived_scenario(
            "scenario1_line", os.path.join(out, "scenario1_line_short.yaml"),
            [("duration_s: 30.0", "duration_s: 6.0")])
        env_port = os.environ.pop("UAV_FOXGLOVE_PORT", None)
        try:
            viewed = harness.run(scenario, os.path.join(out, "viewed"), "--view")
        finally:
            if env_port is not None:
                os.environ["UAV_FOXGLOVE_PORT"] = env_port
        self.assertRegex(viewed.stdout, r"(?m)^  foxglove: ws://127\.0\.0\.1:\d+$")
        self.assertRegex(viewed.stdout, r"(?m)^  viewer: http://127\.0\.0\.1:\d+/ \(pid \d+\)$")
        plain = harness.run(scenario, os.path.join(out, "plain"))
        self.assertEqual(plain.returncode, 0)
        for name in ("vehicle_state.csv", "target_state.csv", "control_motors.csv"):
            with open(os.path.join(out, "viewed", name), "rb") as a, \
                    open(os.path.join(out, "plain", name), "rb") as b:
                self.assertTrue(a.read() == b.read(), "%s differs beside the viewer" % name)
        self.assertEqual(harness.metrics(os.path.join(out, "viewed"))["verdict"], "ok")

    def test_wait_for_client_shows_a_realtime_run_from_its_first_sample(self):
        # GIVEN a short realtime flight started with --view --wait-for-client
        harness.ensure_npm_packages(self, NODE_DIR, PACKAGES)
        out = harness.scratch("foxglove-wait")
        scenario = harness.derived_scenario(
            "scenario1_line", os.path.join(out, "s.yaml"),
            [("duration_s: 30.0", "duration_s: 6.0"), ("mode: lockstep", "mode: realtime")])
        run_log = os.path.join(out, "run.log")
        client_path = os.path.join(out, "client.jsonl")
        run = client = None
        with open(run_log, "w") as log, open(client_path, "w") as client_out, \
                open(os.path.join(out, "client.log"), "w") as client_err:
            try:
                env = dict(os.environ, UAV_FOXGLOVE_PORT="0")
                run = start([harness.RUN_SH, scenario, "--out", os.path.join(out, "run"),
                             "--domain", str(harness.domain()), "--bin", harness.BIN,
                             "--no-build", "--view", "--wait-for-client"],
                            stdout=log, stderr=subprocess.STDOUT, env=env)
                url = []

                def printed():
                    m = re.search(r"(?m)^  foxglove: (ws://127\.0\.0\.1:\d+)$", text(run_log))
                    if m:
                        url.append(m.group(1))
                    return bool(m)

                wait_for("the launcher to print the Foxglove address", printed, 30)
                # WHEN nothing connects for 2 s THEN no service has started
                time.sleep(2.0)
                self.assertIn("waiting for a Foxglove client", text(run_log))
                self.assertNotIn("dynamics: uav_dynamics", text(run_log))
                self.assertFalse(os.path.exists(os.path.join(out, "run", "progress")))
                # WHEN a client connects THEN the run starts, and the client gets it all
                client = start(["node", CLIENT, "--modules", NODE_DIR, "--url", url[0],
                                "--topics", "vehicle/state,sim/events", "--timeout", "120"],
                               stdout=client_out, stderr=client_err)
                run.wait(timeout=120)
                client.wait(timeout=30)
            finally:
                for p in (client, run):
                    kill_group(p)
        self.assertEqual(run.returncode, 0, text(run_log))
        self.assertIn("a Foxglove client connected: starting the run", text(run_log))
        lines = [json.loads(l) for l in text(client_path).splitlines() if l.strip()]
        ticks = [l["value"]["tick"] for l in lines
                 if l["kind"] == "message" and l["topic"] == "vehicle/state"]
        counts = [l for l in lines if l["kind"] == "counts"][0]["counts"]
        print("waited-for client: %d states from tick %d, events %s" % (
            len(ticks), ticks[0], counts.get("sim/events")))
        self.assertEqual(ticks[0], 0)
        self.assertEqual(len(ticks), len(harness.rows(os.path.join(out, "run"),
                                                      "vehicle_state.csv")))
        self.assertEqual(counts.get("sim/events"), 2)  # the start and the end


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
