"""An install is relocatable and needs nothing of the source or build tree.

`cmake --install BUILD --prefix P` into a temporary directory, P moved to another path P2, then
scenario 1 (line, shortened to 8 s, from a scenario file outside the source tree) flown with
P2/bin/uav_run --no-build from a working directory outside the source tree, in a mount namespace
where an empty tmpfs hides the source directory (and the build directory inside it): the run
succeeds, follows (distance_rms_error_m <= 0.10) and draws its figures. No installed executable
names the source directory or the first prefix. The build directory is that of UAV_BIN (its
parent), as ctest sets it. Needs unshare(1) and the right to mount (root, or a user namespace).
"""
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import unittest

import harness

EXECUTABLES = ("uav_dynamics", "uav_world", "uav_world_shadow", "uav_sensors",
               "uav_target_scripted", "uav_target_planner",
               "uav_estimator", "uav_estimator_truth", "uav_detector", "uav_tracker",
               "uav_avoidance", "uav_controller", "uav_recorder", "uav_viewer", "uav_scenario",
               "uav_mcap_info", "uav_metrics", "uav_run")
DATA = ("qos/profiles.xml", "web/index.html", "scenarios/scenario1_line.yaml",
        "scenarios/scenario3_heuristics.yaml", "tools/launch", "tools/launch_policy.py", "tools/plot",
        "tools/compare", "tools/runplot.py",
        "security/make-keys.sh")
FIGURES = ("trajectory.png", "distance.png", "forces.png", "controls.png")


def unshare_command():
    """The unshare(1) prefix that gives a private mount namespace where tmpfs can be mounted, or
    None: as root a plain new mount namespace, else one inside a new user namespace."""
    if shutil.which("unshare") is None:
        return None
    candidates = [["unshare", "--mount"]]
    if os.geteuid() != 0:
        candidates.append(["unshare", "--mount", "--map-root-user"])
    for prefix in candidates:
        probe = subprocess.run(prefix + ["sh", "-c", "mount -t tmpfs none \"$0\"",
                                         tempfile.gettempdir()],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if probe.returncode == 0:
            return prefix
    return None


def inside(path, directory):
    path, directory = os.path.realpath(path), os.path.realpath(directory)
    return path == directory or path.startswith(directory + os.sep)


class Install(unittest.TestCase):
    def test_relocated_install_flies_without_the_source_tree(self):
        root = os.path.realpath(harness.ROOT)
        build = os.path.dirname(harness.BIN)
        if not os.path.isfile(os.path.join(build, "cmake_install.cmake")):
            self.fail("%s is not a configured build directory (UAV_BIN=%s)" % (build, harness.BIN))
        unshare = unshare_command()
        if unshare is None:
            self.skipTest("unshare(1) cannot make a mount namespace here (needs root or user "
                          "namespaces): the source tree cannot be hidden")

        work = harness.scratch("install")
        self.assertFalse(inside(work, root), "the scratch directory %s is inside the source "
                         "tree; set TMPDIR elsewhere" % work)
        first = os.path.join(work, "first-prefix")
        p = subprocess.run(["cmake", "--install", build, "--prefix", first],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=300)
        self.assertEqual(p.returncode, 0, "cmake --install failed:\n" + p.stdout)

        # Relocation: the tree moves; nothing is left at the prefix it was installed to.
        prefix = os.path.join(work, "moved", "opt", "uav-follow")
        os.makedirs(os.path.dirname(prefix))
        shutil.move(first, prefix)
        self.assertFalse(os.path.exists(first))
        for exe in EXECUTABLES:
            self.assertTrue(os.access(os.path.join(prefix, "bin", exe), os.X_OK),
                            "bin/%s is not installed" % exe)
        for f in DATA:
            self.assertTrue(os.path.isfile(os.path.join(prefix, "share", "uav-follow", f)),
                            "share/uav-follow/%s is not installed" % f)
        for tool in ("tools/launch", "tools/plot", "tools/compare", "security/make-keys.sh"):
            self.assertTrue(os.access(os.path.join(prefix, "share", "uav-follow", tool), os.X_OK),
                            "share/uav-follow/%s is not executable" % tool)

        # No installed executable names the source tree (nor the build tree inside it) or the
        # prefix it was installed to.
        needles = {os.fsencode(d) for d in (harness.ROOT, root, first)}
        bindir = os.path.join(prefix, "bin")
        for name in sorted(os.listdir(bindir)):
            with open(os.path.join(bindir, name), "rb") as f:
                data = f.read()
            for needle in needles:
                self.assertNotIn(needle, data, "bin/%s contains the path %s" % (
                    name, os.fsdecode(needle)))

        # The run: a shortened scenario outside the source tree, from a working directory outside
        # it, with the source directory hidden under an empty tmpfs.
        scenario = harness.derived_scenario("scenario1_line", os.path.join(work, "line.yaml"),
                                            [("duration_s: 30.0", "duration_s: 8.0")])
        out = os.path.join(work, "run")
        cwd = os.path.join(work, "cwd")
        os.makedirs(cwd)
        script = ('mount -t tmpfs uav-hidden "$1" && [ -z "$(ls -A "$1")" ] || '
                  '{ echo "could not hide $1" >&2; exit 97; }; shift; cd "$1" && shift; '
                  'exec "$@"')
        cmd = unshare + ["sh", "-c", script, "sh", root, cwd,
                         os.path.join(bindir, "uav_run"), scenario, "--no-build",
                         "--domain", str(harness.domain()), "--out", out]
        env = {k: v for k, v in os.environ.items()
               if not k.startswith("UAV_") and k not in ("PYTHONPATH", "OLDPWD", "PWD")}
        p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             cwd=cwd, env=env, start_new_session=True)
        try:
            stdout, stderr = p.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            stdout, stderr = p.communicate()
            self.fail("the installed run hung:\n" + stdout + stderr)
        report = stdout + stderr
        logs = os.path.join(out, "logs")
        for log in sorted(os.listdir(logs)) if p.returncode != 0 and os.path.isdir(logs) else []:
            with open(os.path.join(logs, log), errors="replace") as f:
                report += "--- %s\n%s\n" % (log, f.read()[-3000:])
        self.assertNotEqual(p.returncode, 97, report)
        self.assertEqual(p.returncode, 0, "uav_run failed:\n" + report)
        self.assertIn("(pid ", stdout)
        self.assertTrue(os.path.isfile(os.path.join(out, "metrics.json")), report)
        m = harness.metrics(out)
        print("installed run:", {k: m[k] for k in ("sim_time_s", "distance_rms_error_m",
                                                   "distance_peak_m")})
        self.assertAlmostEqual(m["sim_time_s"], 8.0, places=6)
        self.assertLessEqual(m["distance_rms_error_m"], 0.10)
        self.assertIn("figures:", stdout)
        for fig in FIGURES:
            path = os.path.join(out, fig)
            self.assertTrue(os.path.isfile(path) and os.path.getsize(path) > 1000,
                            "%s is missing or empty" % fig)
        shutil.rmtree(os.path.join(work, "moved"), ignore_errors=True)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
