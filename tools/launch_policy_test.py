"""Unit tests of the launcher's policy (tools/launch_policy.py): what a service's death means in
each mode, the restart limit and delay, the scheduling, and the run's exit status."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import launch_policy as policy  # noqa: E402


class Realtime(unittest.TestCase):
    def setUp(self):
        self.p = policy.RestartPolicy("realtime", delay_s=0.5)

    def test_a_control_path_service_that_dies_is_restarted_after_the_delay(self):
        # GIVEN a realtime run; WHEN the controller is killed (SIGKILL: 128 + 9) mid-flight
        d = self.p.on_exit("controller", 137, restarts=0, run_ended=False)
        # THEN it is restarted after UAV_RESTART_DELAY: the failsafe holds the vehicle meanwhile
        self.assertEqual(d.action, policy.RESTART)
        self.assertEqual(d.delay_s, 0.5)

    def test_any_status_but_zero_is_a_failure_and_zero_is_done(self):
        for status in (1, 2, 3, 130, 139, 255):
            self.assertEqual(self.p.on_exit("sensors", status, 0, False).action, policy.RESTART,
                             status)
        self.assertEqual(self.p.on_exit("sensors", 0, 0, False).action, policy.FINISHED)

    def test_a_role_the_policy_does_not_name_is_restarted(self):
        # A role added to the role table later (a world service) is a service like the others.
        self.assertEqual(self.p.on_exit("world", 1, 0, False).action, policy.RESTART)

    def test_restarts_are_limited(self):
        # GIVEN a service that keeps dying: restarted max_restarts times, then the run fails
        actions = [self.p.on_exit("avoidance", 137, n, False).action
                   for n in range(policy.MAX_RESTARTS + 1)]
        self.assertEqual(actions, [policy.RESTART] * policy.MAX_RESTARTS + [policy.FAILED])
        self.assertEqual(policy.MAX_RESTARTS, 3)

    def test_dynamics_the_recorder_and_the_composed_process_are_never_restarted(self):
        # The simulation, the recording and the one process holding them all cannot resume.
        for role in ("dynamics", "recorder", "composed"):
            self.assertEqual(self.p.on_exit(role, 137, 0, False).action, policy.FAILED, role)

    def test_the_master_is_never_restarted(self):
        # A swapped dynamics beside a composed process: composed is not the master, dynamics is.
        p = policy.RestartPolicy("realtime", master="dynamics")
        self.assertFalse(p.restartable("dynamics"))
        self.assertTrue(p.restartable("controller"))

    def test_nothing_is_restarted_after_the_end_of_the_run(self):
        d = self.p.on_exit("controller", 1, 0, run_ended=True)
        self.assertEqual(d.action, policy.FAILED)

    def test_the_default_delay_is_zero(self):
        # Well inside vehicle.motor_timeout_s (0.5 s): the motors never stop for a dead
        # controller.
        self.assertEqual(policy.parse_restart_delay(None), 0.0)
        d = policy.RestartPolicy("realtime").on_exit("controller", 137, 0, False)
        self.assertEqual((d.action, d.delay_s), (policy.RESTART, 0.0))


class Lockstep(unittest.TestCase):
    def test_any_death_fails_the_run(self):
        # Every service answers every tick: without one the run cannot go on.
        p = policy.RestartPolicy("lockstep")
        for role in ("controller", "sensors", "target", "recorder", "dynamics", "world"):
            d = p.on_exit(role, 137, 0, False)
            self.assertEqual(d.action, policy.FAILED, role)
            self.assertIn(role, d.why)
        self.assertEqual(p.on_exit("controller", 0, 0, False).action, policy.FINISHED)


class Viewer(unittest.TestCase):
    def test_the_viewers_death_is_noted_never_restarted_nor_stopping_the_run(self):
        for mode in ("realtime", "lockstep"):
            p = policy.RestartPolicy(mode)
            self.assertEqual(p.on_exit("viewer", 139, 0, False).action, policy.NOTED)
            self.assertEqual(p.on_exit("viewer", 0, 0, False).action, policy.FINISHED)

    def test_the_viewers_death_fails_the_run_at_the_end(self):
        self.assertEqual(policy.run_status(0, 139, False, "ok", False), policy.EXIT_FAILED)
        self.assertEqual(policy.run_status(0, 0, False, "ok", False), policy.EXIT_OK)


class Settings(unittest.TestCase):
    def test_restart_delay_accepts_plain_seconds_only(self):
        self.assertEqual(policy.parse_restart_delay("2"), 2.0)
        self.assertEqual(policy.parse_restart_delay("0.25"), 0.25)
        self.assertEqual(policy.parse_restart_delay(".5"), 0.5)
        self.assertEqual(policy.parse_restart_delay(""), 0.0)  # set but empty: unset
        for bad in (".", "-1", "1.2.3", "2s", "1e3", " 1"):
            with self.assertRaises(ValueError) as e:
                policy.parse_restart_delay(bad)
            self.assertIn("UAV_RESTART_DELAY=%s" % bad, str(e.exception))

    def test_sched(self):
        self.assertEqual(policy.parse_sched(None), "fifo")
        self.assertEqual(policy.parse_sched("normal"), "normal")
        with self.assertRaises(ValueError) as e:
            policy.parse_sched("rr")
        self.assertIn("UAV_SCHED=rr", str(e.exception))

    def test_fifo_for_dynamics_and_the_control_path_in_realtime_only(self):
        # GIVEN the registry's rows: the roles declare whether they are on the control path
        rows = [["dynamics", "uav_dynamics", "required", "-", "m", "uav_dynamics", "control"],
                ["target", "uav_target_scripted", "optional", "ticks", "m", "x", "-"],
                ["controller", "uav_controller", "required", "ticks", "m", "x", "control"],
                ["recorder", "uav_recorder", "optional", "-", "m", "x", "-"],
                ["short", "uav_short"]]  # a row without the column: not on the path
        path = policy.control_path(rows)
        self.assertEqual(path, frozenset(("dynamics", "controller")))
        for role in ("dynamics", "controller", "composed"):
            self.assertTrue(policy.fifo(role, "realtime", "fifo", path), role)
            self.assertFalse(policy.fifo(role, "lockstep", "fifo", path), role)
            self.assertFalse(policy.fifo(role, "realtime", "normal", path), role)
        # The person walking, the recorder (it may block on the disk), the viewer, a new role.
        for role in ("target", "recorder", "viewer", "short", "world"):
            self.assertFalse(policy.fifo(role, "realtime", "fifo", path), role)

    def test_bad_mode_or_delay_is_refused(self):
        with self.assertRaises(ValueError):
            policy.RestartPolicy("fast")
        with self.assertRaises(ValueError):
            policy.RestartPolicy("realtime", delay_s=-1)


class ExitStatus(unittest.TestCase):
    def test_statuses(self):
        s = policy.run_status
        self.assertEqual(s(0, None, False, "ok", False), 0)
        self.assertEqual(s(0, None, False, None, False), 0)  # no metrics.json (run.csv off...)
        self.assertEqual(s(0, None, False, "crashed", False), 3)
        # A failure wins over a crash: the crash may come of the failure.
        self.assertEqual(s(1, None, False, "crashed", False), 1)
        self.assertEqual(s(0, None, True, "ok", False), 1)  # the discovery server exited
        self.assertEqual(s(0, None, False, "unreadable", False), 1)
        # An interrupt is the result whatever else happened: stable, 128 + SIGINT.
        for args in ((0, None, False, "ok"), (2, 139, True, "crashed")):
            self.assertEqual(s(*args, True), 130)
        self.assertEqual(policy.EXIT_USAGE, 2)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
