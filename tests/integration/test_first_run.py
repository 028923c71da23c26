"""A newcomer's first command, deploy/run.sh, from a fresh build tree.

The packages: deploy/install-deps.sh's run set (what run.sh installs) has none of the tests'
packages, --tests adds them (what deploy/test.sh installs), and every CMake package a run build
finds belongs to the run set or to what its packages depend on. The build: run.sh configures a
tree of its own (UAV_BUILD_DIR) without the tests (-DUAV_TESTS=OFF), builds exactly the programs
a run needs (every role's executables, as `uav_scenario roles` names them, uav_scenario,
uav_composed, uav_viewer, uav_mcap_info, uav_metrics: no test, no tool a run does not call),
shows its progress as ninja's counts, and flies scenario1_line to a summary of a few lines that
names the verdict and where the figures and the report are; a build that fails shows the log's
tail and exits 1.

The tree is a sibling of the build tree under test, so that a ccache with a base_dir (set here
to the common parent of the source and the build trees) finds that tree's objects: the build
is then mostly cache hits."""
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import unittest

import harness

INSTALL_DEPS = os.path.join(harness.ROOT, "deploy", "install-deps.sh")
TEST_SH = os.path.join(harness.ROOT, "deploy", "test.sh")

# The packages only the tests use (npm is in the test set unless an npm is already there).
TEST_ONLY = {"libgtest-dev", "clang", "libclang-rt-14-dev", "chromium", "nodejs", "npm",
             "stress-ng", "slurm-wlm", "munge", "cyclonedds-dev", "cyclonedds-tools",
             "libyaml-dev"}
# The programs a run needs besides the roles' executables.
RUN_PROGRAMS = {"uav_scenario", "uav_composed", "uav_viewer", "uav_mcap_info", "uav_metrics"}
PROGRESS = re.compile(r"^run\.sh: building (uav_scenario|the programs): (\d+)/(\d+) steps"
                      r"( \(\d+ s\))?$")


def listed(*options):
    p = subprocess.run([INSTALL_DEPS, "--list", *options], stdout=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise AssertionError("install-deps.sh --list %s exited %d" % (" ".join(options),
                                                                      p.returncode))
    return p.stdout.split()


def install_deps_calls(script):
    """The install-deps.sh command lines of a shell script (its comments left out)."""
    with open(script) as f:
        return [line.split("install-deps.sh", 1)[1].strip().strip('"').strip()
                for line in f if "install-deps.sh" in line and not line.lstrip().startswith("#")
                and "$root/deploy/install-deps.sh" in line]


def dependency_closure(packages):
    """The installed packages that `packages` need, themselves included: Depends and
    Pre-Depends followed through dpkg's database (every installed alternative, and the
    installed providers of a virtual package)."""
    p = subprocess.run(["dpkg-query", "-W", "-f",
                        "${Package}\t${db:Status-Abbrev}\t${Depends}, ${Pre-Depends}\t"
                        "${Provides}\n"], stdout=subprocess.PIPE, text=True, check=True)
    depends, providers = {}, {}
    for line in p.stdout.splitlines():
        name, status, deps, provides = line.split("\t")
        if not status.startswith("ii"):
            continue
        names = [re.split(r"[ :(]", d.strip())[0] for d in re.split(r"[,|]", deps)]
        depends[name] = [n for n in names if n]
        for v in provides.split(","):
            v = re.split(r"[ :(]", v.strip())[0]
            if v:
                providers.setdefault(v, []).append(name)
    seen, todo = set(), list(packages)
    while todo:
        n = todo.pop()
        for m in [n] + providers.get(n, []):
            if m in depends and m not in seen:
                seen.add(m)
                todo.extend(depends[m])
    return seen


def owners(path):
    """The Debian packages that installed `path` (dpkg -S), or an empty set."""
    p = subprocess.run(["dpkg", "-S", path], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                       text=True)
    if p.returncode != 0 or not p.stdout:
        return set()
    names = p.stdout.splitlines()[0].rsplit(": ", 1)[0]
    return {n.strip().split(":")[0] for n in names.split(",")}


class Packages(unittest.TestCase):
    def test_the_run_set_has_no_test_package_and_the_test_set_has_them_all(self):
        run, every = listed(), listed("--tests")
        self.assertTrue(run)
        self.assertEqual(sorted(TEST_ONLY & set(run)), [])
        self.assertEqual(sorted(set(run) - set(every)), [], "--tests drops part of the run set")
        wanted = TEST_ONLY - ({"npm"} if shutil.which("npm") else set())
        self.assertEqual(sorted(wanted - set(every)), [])
        for p in ("libfastrtps-dev", "fastddsgen", "libsimbody-dev", "libompl-dev",
                  "python3-matplotlib", "ninja-build", "ccache"):
            self.assertIn(p, run)

    def test_run_sh_installs_the_run_set_and_test_sh_both(self):
        self.assertEqual(install_deps_calls(harness.RUN_SH), ["", ""])
        self.assertEqual(install_deps_calls(TEST_SH), ["--tests"])

    def test_the_options(self):
        p = subprocess.run([INSTALL_DEPS, "--help"], stdout=subprocess.PIPE, text=True)
        self.assertEqual(p.returncode, 0)
        self.assertIn("--tests", p.stdout)
        p = subprocess.run([INSTALL_DEPS, "--no-such-option"], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertIn("--no-such-option", p.stderr)
        # Everything there (as here, where the tests run): nothing to do, and quickly.
        p = subprocess.run([INSTALL_DEPS, "--tests"], stdout=subprocess.PIPE, text=True,
                           timeout=30)
        self.assertEqual((p.returncode, p.stdout), (0, ""))


class FirstRun(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        parent = os.path.dirname(os.path.dirname(harness.BIN))
        cls.tree = tempfile.mkdtemp(prefix="build-first-run-", dir=parent)
        cls.out = harness.scratch("first-run")
        cls.env = dict(os.environ)
        cls.env.pop("UAV_BIN", None)  # ctest's: the tree under test is run.sh's own
        cls.env.pop("UAV_RUN_ID", None)
        cls.env["UAV_BUILD_DIR"] = cls.tree
        cls.env["CMAKE_BUILD_PARALLEL_LEVEL"] = "2"
        base = os.path.commonpath([harness.ROOT, parent])
        if base != "/":
            cls.env["CCACHE_BASEDIR"] = base
        cls.run_sh = subprocess.run([harness.RUN_SH, "scenario1_line", "--out", cls.out,
                                     "--domain", str(harness.domain())],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    env=cls.env, timeout=1200)
        sys.stdout.write(cls.run_sh.stdout)
        sys.stderr.write(cls.run_sh.stderr[-3000:])
        # What this first build left, before the tests below build again.
        bin_dir = os.path.join(cls.tree, "bin")
        cls.built = {e for e in os.listdir(bin_dir) if os.access(os.path.join(bin_dir, e),
                                                                 os.X_OK)} \
            if os.path.isdir(bin_dir) else set()
        cls.log = ""
        if os.path.isfile(os.path.join(cls.tree, "last-build.log")):
            with open(os.path.join(cls.tree, "last-build.log")) as f:
                cls.log = f.read()

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tree, ignore_errors=True)

    def setUp(self):
        self.assertEqual(self.run_sh.returncode, 0, self.run_sh.stderr[-3000:])

    def test_the_tree_has_no_test(self):
        with open(os.path.join(self.tree, "CMakeCache.txt")) as f:
            cache = f.read()
        self.assertIn("UAV_TESTS:BOOL=OFF", cache)
        for package in ("GTest", "CycloneDDS"):
            self.assertNotRegex(cache, r"(?m)^%s_DIR:" % package)
        p = subprocess.run(["ctest", "-N"], cwd=self.tree, stdout=subprocess.PIPE, text=True)
        self.assertIn("Total Tests: 0", p.stdout)

    def test_every_cmake_package_found_is_of_the_run_set(self):
        if shutil.which("dpkg-query") is None:
            self.skipTest("not a Debian system")
        closure = dependency_closure(listed())
        with open(os.path.join(self.tree, "CMakeCache.txt")) as f:
            found = re.findall(r"(?m)^(\w+)_DIR:PATH=(/\S+)$", f.read())
        self.assertGreater(len(found), 5)
        for name, path in found:
            of = owners(path)
            self.assertTrue(of, "%s_DIR %s belongs to no package" % (name, path))
            self.assertTrue(of & closure, "%s_DIR %s belongs to %s, not to the run set or what "
                            "it depends on" % (name, path, sorted(of)))

    def test_it_builds_exactly_the_programs_a_run_needs(self):
        bin_dir = os.path.join(self.tree, "bin")
        roles = subprocess.run([os.path.join(bin_dir, "uav_scenario"), "roles"],
                               stdout=subprocess.PIPE, text=True, check=True).stdout
        wanted = set(RUN_PROGRAMS)
        for line in roles.splitlines():
            wanted |= set(line.split("\t")[5].split())
        self.assertIn("uav_dynamics", wanted)
        self.assertEqual(sorted(self.built - wanted), [], "built, not needed by a run")
        self.assertEqual(sorted(wanted - self.built), [], "needed by a run, not built")
        self.assertIn("Linking CXX executable bin/uav_viewer", self.log)
        self.assertNotRegex(self.log, r"Linking CXX executable bin/\w*(_test|replay_\w+)\b")

    def test_the_progress_lines(self):
        lines = self.run_sh.stdout.splitlines()
        self.assertNotIn("\r", self.run_sh.stdout)  # not a terminal: plain lines
        self.assertTrue(lines[0].startswith("run.sh: configuring %s" % self.tree), lines[0])
        last = {}
        for line in lines:
            m = PROGRESS.match(line)
            if m:
                last[m.group(1)] = m
        self.assertEqual(sorted(last), ["the programs", "uav_scenario"])
        for label, m in last.items():
            # The last line of each build: every step done, and the time it took.
            self.assertEqual(m.group(2), m.group(3), label)
            self.assertIsNotNone(m.group(4), label)
        self.assertGreater(int(last["the programs"].group(3)), 10)

    def test_it_ends_with_a_summary_of_a_few_lines(self):
        lines = self.run_sh.stdout.splitlines()
        ticks = [i for i, line in enumerate(lines) if line.startswith("  sim ")]
        self.assertTrue(ticks)
        summary = lines[ticks[-1] + 1:]
        self.assertLessEqual(len(summary), 8, summary)
        out = self.out
        self.assertIn("figures: %s/{trajectory,distance,forces,controls}.png" % out, summary)
        self.assertIn("report: %s/report.html" % out, summary)
        self.assertIn("metrics (%s/metrics.json):" % out, summary)
        self.assertTrue(any(line.startswith("  verdict ok: 0 crash(es); scenario1_line")
                            for line in summary), summary)
        for name in ("trajectory.png", "distance.png", "forces.png", "controls.png",
                     "report.html", "metrics.json"):
            self.assertTrue(os.path.isfile(os.path.join(out, name)), name)
        # metrics.json stays in its file: none of its keys is printed.
        self.assertNotIn('"verdict"', self.run_sh.stdout)
        self.assertNotIn("distance_rms_error_m", self.run_sh.stdout)

    def test_on_a_terminal_one_line_in_place(self):
        if shutil.which("script") is None:
            self.skipTest("no script(1) to give run.sh a terminal")
        os.remove(os.path.join(self.tree, "bin", "uav_mcap_info"))
        out = harness.scratch("first-run-tty")
        cmd = " ".join(shlex.quote(a) for a in [harness.RUN_SH, "scenario1_line", "--out", out,
                                                "--domain", str(harness.domain()),
                                                "--no-figures"])
        p = subprocess.run(["script", "-qec", cmd, "/dev/null"], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, env=self.env, timeout=300)
        stdout = p.stdout.decode(errors="replace")  # its carriage returns kept
        self.assertEqual(p.returncode, 0, stdout[-3000:])
        first = stdout.split("\n")[0]
        # Shown from the start, each count over the last, the last kept with its time.
        self.assertTrue(first.startswith("run.sh: building uav_scenario\r\x1b[K"), repr(first))
        self.assertIn("\r\x1b[Krun.sh: building the programs: 1/1 steps\r\x1b[K"
                      "run.sh: building the programs: 1/1 steps (", first)
        self.assertTrue(os.path.isfile(os.path.join(self.tree, "bin", "uav_mcap_info")))

    def test_a_failed_build_shows_the_log_and_exits_1(self):
        env = dict(self.env, CMAKE_BUILD_PARALLEL_LEVEL="not-a-number")
        p = subprocess.run([harness.RUN_SH, "scenario1_line", "--out",
                            harness.scratch("first-run-failed"), "--domain",
                            str(harness.domain())], stdout=subprocess.PIPE,
                           stderr=subprocess.PIPE, text=True, env=env, timeout=300)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        log = os.path.join(self.tree, "last-build.log")
        self.assertIn("run.sh: the build failed (full log: %s)" % log, p.stderr)
        # The tail of the log: ninja's own complaint about -j.
        self.assertIn("-j", p.stderr.split("run.sh: the build failed")[0])
        self.assertNotIn("scenario1_line on DDS domain", p.stdout)  # nothing flown


if __name__ == "__main__":
    unittest.main()
