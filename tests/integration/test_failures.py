"""Failures told truthfully: a run whose disk fills up ends with the recorder naming the file and
"No space left on device", its logs still shown (the log on the full disk goes on in a spill file
and on the terminal), and a run directory that cannot be written sends the services' logs to a
temporary directory run.sh names. Both need a small filesystem of their own: a tmpfs, mounted
(as root) for the test and unmounted after it; without the right to mount, they are skipped."""
import os
import re
import shutil
import subprocess
import sys
import time
import unittest

import harness

SCENARIO = "scenario1_line"


class Mount:
    """A tmpfs of `size` at `path` (read-only with ro=True) for a `with` block."""

    def __init__(self, test, path, size, ro=False):
        self.test, self.path, self.size, self.ro = test, path, size, ro

    def __enter__(self):
        os.makedirs(self.path, exist_ok=True)
        p = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%s" % self.size, "tmpfs",
                            self.path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
        if p.returncode != 0:
            self.test.skipTest("cannot mount a tmpfs at %s (needs root or CAP_SYS_ADMIN): %s"
                               % (self.path, p.stdout.strip()))
        if self.ro:
            # A directory that exists but cannot be written: made first, then the mount frozen.
            os.makedirs(os.path.join(self.path, "run"))
            subprocess.run(["mount", "-o", "remount,ro", self.path], check=True)
        return self.path

    def __exit__(self, *exc):
        subprocess.run(["umount", self.path], check=True)


def spilled(stderr):
    """The spill files run.sh named ("the rest of the ROLE log goes here and to FILE")."""
    return re.findall(r"the rest of the \w+ log goes here and to (\S+)", stderr)


class Failures(unittest.TestCase):
    def test_a_full_disk_ends_the_run_naming_the_cause_with_the_logs_shown(self):
        work = harness.scratch("full-disk")
        disk = os.path.join(work, "disk")
        with Mount(self, disk, "300k"):
            out = os.path.join(disk, "run")
            start = time.time()
            p = harness.run(SCENARIO, out, check=False, timeout=300)
            elapsed = time.time() - start
            sys.stderr.write(p.stderr)
            # What was recorded went to the disk as far as it took it: it is full of the run.
            used = sum(os.path.getsize(os.path.join(out, f)) for f in os.listdir(out)
                       if os.path.isfile(os.path.join(out, f)))
            with open(os.path.join(out, "vehicle_state.csv")) as f:
                rows = f.read().count("\n")
        for f in spilled(p.stderr):
            shutil.rmtree(os.path.dirname(f), ignore_errors=True)
        print("failed after %.1f s with %d KiB recorded (%d lines of vehicle_state.csv)"
              % (elapsed, used // 1024, rows))
        # THEN the run failed, soon, and said why: the recorder names the file and the cause
        self.assertEqual(p.returncode, 1, p.stdout)
        self.assertLess(elapsed, 60)
        self.assertIn("No space left on device", p.stderr)
        self.assertRegex(p.stderr, r"uav_recorder: error: .*%s/[\w.]+.*: No space left on device"
                         % re.escape(out))
        self.assertIn("recorder (uav_recorder) failed with exit status 1", p.stderr)
        # AND the logs are not lost with the disk: the recorder's log, which the disk no longer
        # took, went on on the terminal and in a spill file outside it, and run.sh's own
        # summary shows its last lines.
        self.assertIn("run.sh: cannot write %s/logs/recorder.log: No space left on device" % out,
                      p.stderr)
        self.assertRegex(p.stderr, r"  recorder\| uav_recorder: error: .*No space left on device")
        summary = p.stderr[p.stderr.index("recorder (uav_recorder) failed with exit status 1"):]
        self.assertRegex(summary.splitlines()[1], r"^    uav_recorder: error: .*No space left")
        # AND the other services were stopped, not left to time out.
        self.assertIn("stopped after recorder failed", p.stderr)
        # AND nothing is drawn from the cut files.
        self.assertIn("figures: none (the recorder failed)", p.stdout)
        self.assertNotIn("tools/plot failed", p.stderr)
        self.assertGreater(used, 200 * 1024)
        self.assertGreater(rows, 1)

    def test_a_run_directory_that_cannot_be_written_keeps_the_logs_elsewhere(self):
        work = harness.scratch("read-only")
        disk = os.path.join(work, "disk")
        with Mount(self, disk, "64k", ro=True):
            out = os.path.join(disk, "run")
            start = time.time()
            p = harness.run(SCENARIO, out, check=False, timeout=300)
            elapsed = time.time() - start
        sys.stderr.write(p.stderr)
        # THEN run.sh names the directory, the reason and where the logs went instead
        m = re.search(r"run.sh: cannot write the run directory %s: Read-only file system; the "
                      r"services' logs go to (\S+) instead" % re.escape(out), p.stderr)
        self.assertIsNotNone(m, p.stderr)
        logs = m.group(1)
        try:
            self.assertEqual(sorted(os.listdir(logs)),
                             ["controller.log", "dynamics.log", "recorder.log", "target.log"])
            with open(os.path.join(logs, "recorder.log")) as f:
                recorder = f.read()
        finally:
            shutil.rmtree(logs, ignore_errors=True)
        # AND the recorder, which cannot open its files, says which and why; the run fails
        # at once with its log's last lines shown.
        self.assertIn("uav_recorder: error: %s/" % out, recorder)
        self.assertIn(": cannot open for writing: Read-only file system", recorder)
        self.assertEqual(p.returncode, 1)
        self.assertLess(elapsed, 60)
        self.assertRegex(p.stderr, r"recorder \(uav_recorder\) failed with exit status 1; its "
                         r"log:\n    uav_recorder: error: .*Read-only file system")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
