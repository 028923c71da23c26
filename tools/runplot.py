"""Shared helpers of tools/plot and tools/compare: reading a run directory.

A run directory is what deploy/run.sh leaves: one CSV file per recorded topic (header line,
then one row per sample), metrics.json, scenario.yaml and the scenario as resolved,
scenario.json. Everything here is stdlib + numpy;
matplotlib is imported by the scripts only.

A run of several vehicles has a first column vehicle_id in the file of each per-vehicle topic:
Run then keeps every vehicle's rows apart (Run.vehicle_ids, Run.for_vehicle) and its usual
tables (Run.vehicle, Run.target, ...) are the first vehicle's, whose metrics are metrics.json's
top level.
"""
import copy
import csv
import json
import math
import os
import subprocess

import numpy as np

# The tables of per-vehicle topics (attributes of Run): a vehicle_id column in a run of several.
# Which tables are per vehicle (a run of several has a vehicle_id column in them) is the topic
# table's (uav_scenario topics --json: per_vehicle), which run.sh writes beside the scenario as
# topics.json; besides the topics, the recorder's own vehicle_clearance.csv. The events stay
# whole: the end of the run is an event of the run, whichever vehicle it names.
RECORDER_PER_VEHICLE = ("vehicle_clearance.csv",)
RUN_WIDE = ("sim_events.csv",)

# Files without which there is nothing to draw.
PLOT_REQUIRED = ("vehicle_state.csv", "target_state.csv", "control_debug.csv")
COMPARE_REQUIRED = ("vehicle_state.csv", "target_state.csv")

GRAVITY = 9.81  # [m/s^2]; the same value as the report's hover thrust 9.81 m/s^2


class RunError(Exception):
    """A run directory that cannot be used: the message names the directory and the file."""


# --------------------------------------------------------------------------------------------
# CSV


class Table:
    """The columns of one CSV file as numpy arrays, by header name.

    Numeric columns are float arrays; a column with any non-numeric cell keeps its strings.
    A row with the wrong number of fields (a run interrupted while writing) is dropped, and so is
    a last line without its newline."""

    def __init__(self, path, names, columns, dropped=0):
        self.path = path
        self.names = list(names)
        self.columns = columns
        self.dropped = dropped

    def __len__(self):
        return len(self.columns[self.names[0]]) if self.names else 0

    def __contains__(self, name):
        return name in self.columns

    def __getitem__(self, name):
        return self.columns[name]

    def get(self, name, default=None):
        return self.columns.get(name, default)

    def select(self, mask):
        return Table(self.path, self.names, {n: c[mask] for n, c in self.columns.items()},
                     self.dropped)


def _column(cells):
    try:
        return np.array([float(c) if c != "" else math.nan for c in cells], dtype=float)
    except ValueError:
        return np.array(cells, dtype=object)


def read_csv(path):
    with open(path, newline="") as f:
        text = f.read()
    lines = text.splitlines(keepends=True)
    dropped = 0
    if lines and not lines[-1].endswith(("\n", "\r")):
        lines = lines[:-1]  # the writer was stopped in the middle of this row
        dropped += 1
    reader = csv.reader(lines)
    header = next(reader, None)
    if not header:
        return Table(path, [], {}, dropped)
    header = [h.strip() for h in header]
    rows = []
    for row in reader:
        if len(row) == len(header):
            rows.append(row)
        elif row:
            dropped += 1
    cells = list(zip(*rows)) if rows else [()] * len(header)
    columns = {}
    for name, col in zip(header, cells):
        columns[name] = _column(col) if rows else np.zeros(0, dtype=float)
    return Table(path, header, columns, dropped)


# --------------------------------------------------------------------------------------------
# The scenario as resolved: scenario.json, which run.sh writes beside scenario.yaml with
# `uav_scenario resolve` (every key of every section, defaults included, keys as in the file).


def _resolve_with_binary(yaml_path):
    """`uav_scenario resolve` on a scenario file, for a run directory older than scenario.json;
    None without the binary or for a file it refuses."""
    exe = _scenario_tool()
    if not exe:
        return None
    p = subprocess.run([exe, "resolve", yaml_path], stdout=subprocess.PIPE,
                       stderr=subprocess.DEVNULL, text=True)
    return json.loads(p.stdout) if p.returncode == 0 else None


def _scenario_tool():
    here = os.path.dirname(os.path.abspath(__file__))
    candidates = [os.environ.get("UAV_BIN", ""), os.path.join(here, "..", "build", "bin"),
                  os.path.join(here, "..", "..", "..", "bin")]
    for d in candidates:
        exe = os.path.join(d, "uav_scenario") if d else ""
        if exe and os.access(exe, os.X_OK):
            return exe
    return None


def per_vehicle_files(run_dir):
    """The CSV files of the run's per-vehicle topics (topics.json, else `uav_scenario topics
    --json`) and the recorder's per-vehicle files; None when neither is there."""
    topics = None
    try:
        with open(os.path.join(run_dir, "topics.json")) as f:
            topics = json.load(f)
    except (OSError, ValueError):
        exe = _scenario_tool()
        if exe:
            p = subprocess.run([exe, "topics", "--json"], stdout=subprocess.PIPE,
                               stderr=subprocess.DEVNULL, text=True)
            topics = json.loads(p.stdout) if p.returncode == 0 else None
    if not isinstance(topics, list):
        return None
    return {t["csv"] for t in topics if t.get("per_vehicle")} | set(RECORDER_PER_VEHICLE)


def read_scenario(run_dir):
    """The run's resolved scenario as a dict of sections ({} when the directory has none)."""
    try:
        with open(os.path.join(run_dir, "scenario.json")) as f:
            data = json.load(f)
        return data if isinstance(data, dict) else {}
    except (OSError, ValueError):
        pass
    yaml_path = os.path.join(run_dir, "scenario.yaml")
    if os.path.isfile(yaml_path):
        data = _resolve_with_binary(yaml_path)
        if isinstance(data, dict):
            return data
    return {}


def scenario_number(scenario, section, key):
    """A number of the resolved scenario, or nan when the run directory has no scenario."""
    value = scenario.get(section, {}) if isinstance(scenario, dict) else {}
    value = value.get(key) if isinstance(value, dict) else None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    return float(value)


# --------------------------------------------------------------------------------------------
# metrics.json


def read_metrics(run_dir):
    """The metrics of a run, or None when it has none (interrupted) or it is unreadable."""
    try:
        with open(os.path.join(run_dir, "metrics.json")) as f:
            data = json.load(f)
        return data if isinstance(data, dict) else None
    except (OSError, ValueError):
        return None


# Lists of maps flatten() spreads by index (the per-vehicle metrics).
SPREAD_LISTS = ("vehicles",)


def flatten(metrics, prefix=""):
    """Nested maps become dotted keys: samples_received.vehicle/state; the per-vehicle list its
    length ("[3]") and each vehicle's keys by index: vehicles[0].distance_peak_m."""
    out = {}
    for key, value in metrics.items():
        name = prefix + str(key)
        if isinstance(value, dict):
            out.update(flatten(value, name + "."))
        elif (key in SPREAD_LISTS and isinstance(value, list) and value
              and all(isinstance(v, dict) for v in value)):
            out[name] = "[%d]" % len(value)
            for i, v in enumerate(value):
                out.update(flatten(v, "%s[%d]." % (name, i)))
        else:
            out[name] = value
    return out


def fmt(value, digits=4):
    """A metric as text: integers exactly, other numbers with `digits` significant digits."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        if value == 0:
            return "0"
        return "%.*g" % (digits, value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt(v, digits) for v in value) + "]"
    return str(value)


# --------------------------------------------------------------------------------------------
# A run directory


def check_run_dir(run_dir, required, tool):
    """Raises RunError naming the directory and the first required file it lacks."""
    if not os.path.isdir(run_dir):
        raise RunError("%s: %s: no such run directory" % (tool, run_dir))
    for name in required:
        if not os.path.isfile(os.path.join(run_dir, name)):
            raise RunError("%s: %s: missing %s (not a complete run directory)"
                           % (tool, run_dir, name))


def finite(a):
    """The finite values of a, as a float array."""
    a = np.asarray(a, dtype=float)
    return a[np.isfinite(a)]


def intervals(time_s, flag):
    """[(t_start, t_end), ...] of the stretches where flag is true."""
    flag = np.asarray(flag, dtype=bool)
    out = []
    if len(flag) == 0:
        return out
    edges = np.flatnonzero(np.diff(np.concatenate(([0], flag.astype(int), [0]))))
    dt = float(np.median(np.diff(time_s))) if len(time_s) > 1 else 0.0
    for a, b in zip(edges[0::2], edges[1::2]):
        out.append((float(time_s[a]), float(time_s[b - 1]) + dt))
    return out


class Run:
    """The recorded data of one run directory."""

    def __init__(self, run_dir, required=PLOT_REQUIRED, tool="plot"):
        check_run_dir(run_dir, required, tool)
        self.dir = os.path.abspath(run_dir)
        self.label = os.path.basename(os.path.normpath(self.dir))
        self.metrics = read_metrics(run_dir)
        self.scenario = read_scenario(run_dir)
        self.warnings = []

        def table(name):
            path = os.path.join(run_dir, name)
            if not os.path.isfile(path):
                return None
            try:
                t = read_csv(path)
            except (OSError, UnicodeDecodeError, csv.Error) as e:
                if name in required:
                    raise RunError("%s: %s: cannot read %s: %s" % (tool, run_dir, name, e))
                self.warnings.append("cannot read %s: %s" % (name, e))
                return None
            if t.dropped:
                self.warnings.append("%s: dropped %d incomplete row(s)" % (name, t.dropped))
            return t

        self.vehicle = table("vehicle_state.csv")
        self.target = table("target_state.csv")
        self.debug = table("control_debug.csv")
        self.motors = table("control_motors.csv")
        self.avoidance = table("avoidance_command.csv")
        self.path = table("target_path.csv")
        self.footprint = table("world_footprint.csv")
        self.clearance = table("vehicle_clearance.csv")
        self.events = table("sim_events.csv")
        self.status = table("control_status.csv")
        # Runs with an estimator, wind or a position fix (scenario 5).
        self.estimate = table("vehicle_estimate.csv")
        self.wind = table("world_wind.csv")
        self.fixes = table("sensors_position.csv")
        for name, t in (("vehicle_state.csv", self.vehicle), ("target_state.csv", self.target),
                        ("control_debug.csv", self.debug)):
            if name in required and (t is None or "time_s" not in t):
                raise RunError("%s: %s: %s has no time_s column" % (tool, run_dir, name))
        # Several vehicles: every vehicle's rows apart, the first vehicle's in the usual places.
        self.vehicle_label = None  # the vehicle a view (for_vehicle) shows
        self._by_vehicle = {}
        self.vehicle_ids = self._vehicle_ids()
        if self.several_vehicles():
            files = per_vehicle_files(run_dir)
            for attr, t in list(vars(self).items()):
                if not isinstance(t, Table) or os.path.basename(t.path) in RUN_WIDE:
                    continue
                # Without the topic table: the tables the recorder gave a vehicle_id column.
                if os.path.basename(t.path) not in (files or ()) and (
                        files is not None or "vehicle_id" not in t):
                    continue
                if "vehicle_id" not in t:
                    self.warnings.append("%s has no vehicle_id column in a run of %d vehicles"
                                         % (os.path.basename(t.path), len(self.vehicle_ids)))
                    continue
                ids = t["vehicle_id"]
                self._by_vehicle[attr] = {v: t.select(ids == v) for v in self.vehicle_ids}
            self._show(self.vehicle_ids[0])

    # -- vehicles -------------------------------------------------------------------------
    def _vehicle_ids(self):
        """The vehicles of the run in its order: metrics.json's, else those vehicle_state.csv
        names (in the order of their first rows), else one, unnamed (None)."""
        listed = self.metrics.get("vehicles") if self.metrics else None
        if isinstance(listed, list) and listed:
            ids = [v.get("vehicle_id") for v in listed if isinstance(v, dict)]
            if ids and all(isinstance(i, int) and not isinstance(i, bool) for i in ids):
                return [float(i) for i in ids]
        v = self.vehicle
        if v is not None and "vehicle_id" in v and len(v):
            col = v["vehicle_id"]
            _, first = np.unique(col, return_index=True)
            return [float(col[i]) for i in sorted(first)]
        return [None]

    def several_vehicles(self):
        return len(self.vehicle_ids) > 1

    def _show(self, vid):
        for attr, split in self._by_vehicle.items():
            setattr(self, attr, split.get(vid))

    def for_vehicle(self, vid):
        """The run as one vehicle sees it: its rows in the per-vehicle tables, its metrics."""
        view = copy.copy(self)
        view._show(vid)
        view.vehicle_label = vid
        return view

    def vehicle_metrics(self, vid=None):
        """metrics.json's object of vehicle vid (default: the view's, else the first), or None."""
        listed = self.metrics.get("vehicles") if self.metrics else None
        if not isinstance(listed, list):
            return None
        want = vid if vid is not None else (
            self.vehicle_label if self.vehicle_label is not None else self.vehicle_ids[0])
        for v in listed:
            if isinstance(v, dict) and v.get("vehicle_id") == want:
                return v
        return None

    def persons(self):
        """[(person, [vehicle ids])]: who follows whom, from metrics.json (each vehicle its own
        person without it), in the order of the vehicles."""
        out = {}
        for vid in self.vehicle_ids:
            m = self.vehicle_metrics(vid)
            p = m.get("person") if m else None
            key = p if isinstance(p, int) and not isinstance(p, bool) else ("vehicle", vid)
            out.setdefault(key, []).append(vid)
        return list(out.items())

    # -- scenario values ------------------------------------------------------------------
    @property
    def name(self):
        if self.metrics and isinstance(self.metrics.get("scenario"), str):
            return self.metrics["scenario"]
        run = self.scenario.get("run", {})
        if isinstance(run, dict) and isinstance(run.get("name"), str):
            return run["name"]
        return self.label

    @property
    def follow_distance(self):
        mine = self.vehicle_metrics() if self.vehicle_label is not None else None
        m = (mine or self.metrics or {}).get("follow_distance_m")
        if isinstance(m, (int, float)) and not isinstance(m, bool):
            return float(m)
        return scenario_number(self.scenario, "controller", "follow_distance")

    @property
    def height(self):
        mine = self.vehicle_metrics() if self.vehicle_label is not None else None
        h = mine.get("height_m") if mine else None
        if isinstance(h, (int, float)) and not isinstance(h, bool):
            return float(h)
        return scenario_number(self.scenario, "controller", "height")

    @property
    def radius_m(self):
        return scenario_number(self.scenario, "vehicle", "radius_m")

    @property
    def settle_s(self):
        return scenario_number(self.scenario, "run", "settle_s")

    @property
    def duration_s(self):
        return scenario_number(self.scenario, "run", "duration_s")

    @property
    def mass_kg(self):
        return scenario_number(self.scenario, "vehicle", "mass_kg")

    @property
    def max_motor_thrust(self):
        return scenario_number(self.scenario, "vehicle", "max_motor_thrust_n")

    def max_tilt(self):
        if self.debug is not None and "max_tilt_rad" in self.debug and len(self.debug):
            v = self.debug["max_tilt_rad"]
            v = v[np.isfinite(v)]
            if len(v):
                return float(np.max(v))
        return scenario_number(self.scenario, "controller", "max_tilt")

    def has_service(self, role):
        services = self.scenario.get("services")
        return isinstance(services, dict) and role in services

    def obstacles(self):
        world = self.scenario.get("world", {})
        obs = world.get("obstacles") if isinstance(world, dict) else None
        return [o for o in obs if isinstance(o, dict)] if isinstance(obs, list) else []

    # -- derived series -------------------------------------------------------------------
    def end_time(self):
        t = self.vehicle["time_s"] if self.vehicle is not None else np.zeros(0)
        return float(t[-1]) if len(t) else 0.0

    def end_event(self):
        """The text of the end event in sim_events.csv, or None when there is none."""
        if self.events is None or "kind" not in self.events or not len(self.events):
            return None
        kinds = [str(k) for k in self.events["kind"]]
        texts = self.events.get("text")
        for i in range(len(kinds) - 1, -1, -1):
            if kinds[i] == "end":
                return str(texts[i]) if texts is not None else "end"
        return None

    def interrupted(self):
        """A short description when the run did not reach its planned end, else None."""
        if self.vehicle is None or not len(self.vehicle):
            return "no vehicle samples recorded"
        end = self.end_time()
        event = self.end_event()
        if event and any(w in event for w in ("signal", "stopped", "fail", "abort", "timeout")):
            return "%s at %.4g s" % (event, end)
        dur = self.duration_s
        t = self.vehicle["time_s"]
        dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
        if math.isfinite(dur) and dur - end > 1.5 * dt + 1e-9:
            return "ended at %.4g s of %.4g s" % (end, dur)
        return None

    def distance(self):
        """(time_s, horizontal distance [m], altitude error [m]) on the ticks both the vehicle
        and the target have; altitude error = z - (target z + height)."""
        v, t = self.vehicle, self.target
        if v is None or t is None or not len(v) or not len(t):
            return np.zeros(0), np.zeros(0), np.zeros(0)
        if "tick" in v and "tick" in t:
            _, iv, it = np.intersect1d(v["tick"], t["tick"], return_indices=True)
        else:
            n = min(len(v), len(t))
            iv = it = np.arange(n)
        dx = v["x_m"][iv] - t["x_m"][it]
        dy = v["y_m"][iv] - t["y_m"][it]
        alt = v["z_m"][iv] - (t["z_m"][it] + self.height)
        return v["time_s"][iv], np.hypot(dx, dy), alt

    def title(self):
        """The scenario name, the run directory when its name differs, and a note when the run
        was interrupted or has no metrics."""
        text = self.name
        if self.label != self.name:
            text += "  (%s)" % self.label
        if self.vehicle_label is not None:
            text += "  [vehicle_id %s, one of %d vehicles]" % (vehicle_name(self.vehicle_label),
                                                               len(self.vehicle_ids))
        note = self.interrupted()
        if note:
            text += "  [interrupted: %s]" % note
        if self.metrics is None:
            text += "  [no metrics.json]"
        return text


def vehicle_name(vid):
    """A vehicle_id as text: 3, not 3.0 (the CSV columns are floats)."""
    if vid is None:
        return "?"
    return "%d" % vid if float(vid).is_integer() else str(vid)


def separation(run):
    """(time_s, smallest separation [m], the pair (id, id)) per tick of a run of several vehicles:
    the distance between two vehicles' centres less 2 vehicle.radius_m, at the ticks where
    vehicle_state.csv has every vehicle; empty arrays for one vehicle."""
    empty = np.zeros(0), np.zeros(0), []
    split = run._by_vehicle.get("vehicle") if run.several_vehicles() else None
    if not split:
        return empty
    tables = [split[v] for v in run.vehicle_ids if split.get(v) is not None]
    if len(tables) < 2 or any(not len(t) or "tick" not in t for t in tables):
        return empty
    ticks = tables[0]["tick"]
    for t in tables[1:]:
        ticks = np.intersect1d(ticks, t["tick"])
    if not len(ticks):
        return empty
    pos = []
    for t in tables:
        _, idx, _ = np.intersect1d(t["tick"], ticks, return_indices=True)
        pos.append(np.stack([t["x_m"][idx], t["y_m"][idx], t["z_m"][idx]], axis=1))
    best = np.full(len(ticks), np.inf)
    pair = np.zeros((len(ticks), 2), dtype=int)
    for i in range(len(pos)):
        for j in range(i + 1, len(pos)):
            d = np.linalg.norm(pos[i] - pos[j], axis=1) - 2.0 * run.radius_m
            closer = d < best
            best[closer] = d[closer]
            pair[closer] = (i, j)
    _, idx, _ = np.intersect1d(tables[0]["tick"], ticks, return_indices=True)
    ids = [v for v in run.vehicle_ids if split.get(v) is not None]
    return tables[0]["time_s"][idx], best, [(ids[a], ids[b]) for a, b in pair]


# --------------------------------------------------------------------------------------------
# Drawing helpers that only use the methods of a matplotlib Axes (no import here).


def padded(lo, hi, frac=0.08, minimum=1e-3):
    span = max(hi - lo, minimum)
    return lo - frac * span, hi + frac * span


def zoom_inset(ax, t, series, t0, refs=(), ylabel=None):
    """An inset with the part after t0 on its own y scale when the transient before t0 would
    flatten it in the main axes, placed in the half of the axes (above or below) that the data
    after t0 leaves free (inset.in_lower_half says which). series: [(y, style dict)].
    Returns the inset, or None when no zoom is needed."""
    keep = t >= t0
    if keep.sum() < 5:
        return None
    after = [finite(y[keep]) for y, _ in series]
    after = [a for a in after if len(a)]
    whole = [finite(y) for y, _ in series]
    whole = [a for a in whole if len(a)]
    if not after or not whole:
        return None
    lo = min(a.min() for a in after)
    hi = max(a.max() for a in after)
    for r in refs:
        lo, hi = min(lo, r), max(hi, r)
    w_lo = min(a.min() for a in whole)
    w_hi = max(a.max() for a in whole)
    if (hi - lo) > 0.3 * (w_hi - w_lo):
        return None  # already readable in the main axes
    y0, y1 = ax.get_ylim()
    middle = ((lo + hi) / 2 - y0) / (y1 - y0) if y1 > y0 else 0.5
    if middle > 0.5:
        bounds = (0.50, 0.15, 0.48, max(0.25, min(0.42, (lo - y0) / (y1 - y0) - 0.25)))
    else:
        bottom = max(0.35, (hi - y0) / (y1 - y0) + 0.06)
        bounds = (0.50, bottom, 0.48, min(0.42, 0.86 - bottom))
    ins = ax.inset_axes(bounds)
    for y, style in series:
        ins.plot(t[keep], y[keep], **style)
    for r in refs:
        ins.axhline(r, color="tab:red", ls="--", lw=1.0)
    ins.set_xlim(t[keep][0], t[keep][-1])
    ins.set_ylim(*padded(lo, hi, 0.15, 1e-4))
    ins.tick_params(labelsize=7)
    ins.set_title("after settling (t >= %g s), zoomed" % t0, fontsize=8)
    if ylabel:
        ins.set_ylabel(ylabel, fontsize=7)
    ins.grid(alpha=0.3)
    ins.in_lower_half = middle > 0.5
    return ins


def footprint_cells(run):
    """(x, y, size) arrays of the occupied cells of world_footprint.csv, or None."""
    f = run.footprint
    if f is None or not len(f) or "x_m" not in f or "y_m" not in f:
        return None
    size = f["size_m"] if "size_m" in f else np.full(len(f), 0.05)
    ok = np.isfinite(f["x_m"]) & np.isfinite(f["y_m"]) & np.isfinite(size)
    return f["x_m"][ok], f["y_m"][ok], size[ok]
