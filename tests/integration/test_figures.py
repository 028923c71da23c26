"""The figures of a run and the comparison of runs, on real short runs.

Two 6 s runs of scenario 1 (sine) are flown with deploy/run.sh; then
- tools/plot writes trajectory.png, distance.png, forces.png and controls.png: valid PNGs of a
  readable size, not trivially small;
- tools/plot copes with an interrupted run (rows cut, a half-written last line, no metrics.json);
- tools/compare prints every metrics key of the runs with one column per run and writes
  compare_distance.png and compare_trajectory.png;
- a run directory without control_debug.csv, or a missing directory, is refused with exit
  status 2 and a message naming it.
The tools are executables (their own interpreter has matplotlib); this test only runs them, so
it needs nothing beyond the standard library."""
import json
import os
import shutil
import signal
import struct
import subprocess
import sys
import time
import unittest

import harness

TOOLS = os.path.join(harness.ROOT, "tools")
PLOT = os.path.join(TOOLS, "plot")
COMPARE = os.path.join(TOOLS, "compare")
FIGURES = ("trajectory.png", "distance.png", "forces.png", "controls.png")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def fly(scenario, out, timeout=300):
    """deploy/run.sh in its own process group, so that nothing it started can outlive it: on a
    timeout or an error the whole group is stopped (TERM, then KILL)."""
    cmd = [harness.RUN_SH, scenario, "--out", out, "--domain", str(harness.domain()),
           "--no-build"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        stdout, stderr = p.communicate(timeout=timeout)
    except BaseException:
        stop_group(p)
        raise
    if p.returncode != 0:
        logs = os.path.join(out, "logs")
        for log in sorted(os.listdir(logs)) if os.path.isdir(logs) else []:
            with open(os.path.join(logs, log), errors="replace") as f:
                stderr += "--- %s\n%s\n" % (log, f.read()[-3000:])
        raise AssertionError("run.sh %s exited %d\n%s%s" % (scenario, p.returncode, stdout,
                                                             stderr))
    return stdout


def stop_group(p):
    for sig, wait in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            return
        try:
            p.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def processes_mentioning(text):
    """pids of the processes whose command line contains text (Linux /proc)."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            with open("/proc/%s/cmdline" % pid, "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmdline:
            found.append((int(pid), cmdline.strip()))
    return found


def tool(*args, timeout=180):
    """Runs one of the tools; returns the CompletedProcess (a hung tool is killed)."""
    return subprocess.run(list(args), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True, timeout=timeout)


def png_size(path):
    """(width, height) from the IHDR chunk; raises AssertionError if not a PNG."""
    with open(path, "rb") as f:
        head = f.read(24)
    if len(head) < 24 or head[:8] != PNG_SIGNATURE:
        raise AssertionError("%s: not a PNG file (signature %r)" % (path, head[:8]))
    if head[12:16] != b"IHDR":
        raise AssertionError("%s: the first chunk is %r, not IHDR" % (path, head[12:16]))
    return struct.unpack(">II", head[16:24])


class Figures(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = harness.scratch("figures")
        scenario = harness.derived_scenario(
            "scenario1_sine", os.path.join(cls.work, "fig_sine.yaml"),
            [("duration_s: 30.0", "duration_s: 6.0")])
        cls.run_a = os.path.join(cls.work, "run_a")
        cls.run_b = os.path.join(cls.work, "run_b")
        for out in (cls.run_a, cls.run_b):
            fly(scenario, out)
        print("runs in", cls.work, file=sys.stderr)

    def assert_figure(self, path):
        self.assertTrue(os.path.isfile(path), "%s was not written" % path)
        width, height = png_size(path)
        self.assertGreater(width, 300, path)
        self.assertGreater(height, 300, path)
        self.assertGreater(os.path.getsize(path), 10 * 1024, "%s is suspiciously small" % path)

    def test_00_no_process_left_behind(self):
        # run.sh has returned: none of the services it started (they all got --out RUN_DIR)
        # may still be running.
        deadline = time.time() + 5.0
        left = processes_mentioning(self.work)
        while left and time.time() < deadline:
            time.sleep(0.2)
            left = processes_mentioning(self.work)
        self.assertEqual(left, [], "processes left behind by the runs")

    def test_plot_writes_four_figures(self):
        for name in FIGURES:
            path = os.path.join(self.run_a, name)
            if os.path.exists(path):
                os.remove(path)
        p = tool(PLOT, self.run_a)
        self.assertEqual(p.returncode, 0, p.stderr)
        for name in FIGURES:
            self.assert_figure(os.path.join(self.run_a, name))
            self.assertIn(name, p.stdout)

    def test_plot_out_directory(self):
        out = os.path.join(self.work, "figures_b")
        p = tool(PLOT, self.run_b, "--out", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        for name in FIGURES:
            self.assert_figure(os.path.join(out, name))

    def test_plot_interrupted_run(self):
        # A run stopped in the middle: half the rows, a half-written last line, no metrics.
        cut = os.path.join(self.work, "interrupted")
        shutil.rmtree(cut, ignore_errors=True)
        shutil.copytree(self.run_a, cut, ignore=shutil.ignore_patterns("*.png"))
        os.remove(os.path.join(cut, "metrics.json"))
        for name in ("vehicle_state.csv", "target_state.csv", "control_debug.csv",
                     "control_motors.csv"):
            path = os.path.join(cut, name)
            with open(path) as f:
                lines = f.readlines()
            keep = lines[:len(lines) // 2]
            with open(path, "w") as f:
                f.writelines(keep)
                f.write(lines[len(lines) // 2][:17])  # no newline: cut mid-row
        p = tool(PLOT, cut)
        self.assertEqual(p.returncode, 0, p.stderr)
        for name in FIGURES:
            self.assert_figure(os.path.join(cut, name))

    def test_plot_refuses_missing_control_debug(self):
        broken = os.path.join(self.work, "no_control_debug")
        shutil.rmtree(broken, ignore_errors=True)
        shutil.copytree(self.run_a, broken, ignore=shutil.ignore_patterns("*.png"))
        os.remove(os.path.join(broken, "control_debug.csv"))
        p = tool(PLOT, broken)
        self.assertEqual(p.returncode, 2, p.stdout + p.stderr)
        self.assertIn("control_debug.csv", p.stderr)
        self.assertIn(broken, p.stderr)
        self.assertFalse(any(os.path.exists(os.path.join(broken, n)) for n in FIGURES))

    def test_plot_refuses_missing_directory(self):
        missing = os.path.join(self.work, "does_not_exist")
        p = tool(PLOT, missing)
        self.assertEqual(p.returncode, 2)
        self.assertIn(missing, p.stderr)

    def test_compare_two_runs(self):
        out = os.path.join(self.work, "compare")
        p = tool(COMPARE, self.run_a, self.run_b, "--out", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        lines = p.stdout.splitlines()
        header = lines[0].split()
        self.assertEqual(header[-2:], ["run_a", "run_b"], lines[0])
        with open(os.path.join(self.run_a, "metrics.json")) as f:
            metrics = json.load(f)

        def keys(d, prefix=""):
            for k, v in d.items():
                if isinstance(v, dict):
                    yield from keys(v, prefix + k + ".")
                else:
                    yield prefix + k

        rows = {line.split()[0]: line.split()[1:] for line in lines[2:] if line.strip()}
        for key in keys(metrics):
            self.assertIn(key, rows, "compare does not print %s" % key)
            self.assertEqual(len(rows[key]), 2, "row %s: %r" % (key, rows[key]))
        # 4 significant digits: the same value for two runs of the same scenario and seed.
        mean = rows["distance_mean_m"]
        self.assertEqual(mean[0], "%.4g" % metrics["distance_mean_m"])
        self.assertEqual(rows["steps"], [str(metrics["steps"])] * 2)
        for name in ("compare_distance.png", "compare_trajectory.png"):
            self.assert_figure(os.path.join(out, name))

    def test_compare_refuses_missing_directory(self):
        missing = os.path.join(self.work, "not_a_run")
        p = tool(COMPARE, self.run_a, missing, "--out", os.path.join(self.work, "cmp_bad"))
        self.assertEqual(p.returncode, 2)
        self.assertIn(missing, p.stderr)

    def test_help(self):
        for exe in (PLOT, COMPARE):
            p = tool(exe, "--help")
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertIn("RUN_DIR", p.stdout)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
