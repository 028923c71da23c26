"""The launcher's policy (tools/launch), pure: what a service's death means, which service is
restarted after what delay, which ones run under SCHED_FIFO, and the run's exit status. No
process, clock or file here: tools/launch asks, this answers, and launch_policy_test.py drives
it case by case.

The roles themselves come from the scenario (uav_scenario services FILE, the role table's order);
this module only names the few roles whose death or scheduling is special, and treats any other
role (one added to the table later) as a service of the control path's periphery: restarted in
realtime, under the normal scheduler.
"""

# The exit statuses of a run (run.sh --help prints the same).
EXIT_OK = 0  # every service succeeded and no vehicle crashed
EXIT_FAILED = 1  # a service failed, was stopped, the viewer died, the discovery server exited...
EXIT_USAGE = 2  # a bad scenario or option: nothing was started
EXIT_CRASHED = 3  # the services succeeded, a vehicle crashed (metrics.json "verdict": "crashed")
EXIT_INTERRUPTED = 130  # SIGINT, SIGTERM or SIGHUP stopped the run (128 + SIGINT, as a shell has)

# At most this many restarts of one role in one run; the next death fails the run.
MAX_RESTARTS = 3

# Never restarted: dynamics is the simulation (its end is the run's end), a restarted recorder
# would start a new recording over the old one, and the composed process is all of them.
NEVER_RESTARTED = frozenset(("dynamics", "recorder", "composed"))

# Realtime with UAV_SCHED=fifo: dynamics and the control path run under SCHED_FIFO, so other
# work on the machine cannot hold a tick or a command back. Which roles are on the control path
# each role declares (the registry: uav_scenario roles, its last column); the composed process
# carries them. The target (a person walking) and the recorder (which may block on the disk)
# declare they are not, and stay under the normal scheduler.
FIFO_PRIORITY = 10
# The discovery server of --hosts, above the services (in both modes): see tools/launch.
DISCOVERY_FIFO_PRIORITY = 11

# What the launcher does about a process that ended.
FINISHED = "finished"  # exit status 0: done
RESTART = "restart"  # restart it after Decision.delay_s; the others fly on
FAILED = "failed"  # the run failed: stop everything (lockstep cannot go on without it)
NOTED = "noted"  # the viewer died: the run goes on, and exits 1 at the end


class Decision:
    __slots__ = ("action", "delay_s", "why")

    def __init__(self, action, delay_s=0.0, why=""):
        self.action, self.delay_s, self.why = action, delay_s, why

    def __repr__(self):
        return "Decision(%s, %s, %r)" % (self.action, self.delay_s, self.why)


def parse_restart_delay(text):
    """UAV_RESTART_DELAY (seconds, a plain non-negative decimal; None or "" is unset: 0).
    Raises ValueError naming the variable and the value."""
    if not text:
        return 0.0
    ok = all(c in "0123456789." for c in text) and text.count(".") <= 1 \
        and text != "."
    if not ok:
        raise ValueError("UAV_RESTART_DELAY=%s is not a number of seconds" % text)
    return float(text)


def parse_sched(text):
    """UAV_SCHED: "fifo" (the default, None) or "normal"; raises ValueError otherwise."""
    sched = text or "fifo"
    if sched not in ("fifo", "normal"):
        raise ValueError("UAV_SCHED=%s: use fifo or normal" % text)
    return sched


def fifo(role, mode, sched, control_path):
    """Whether ROLE runs under SCHED_FIFO (where the OS allows it) in a run of MODE, the roles
    on the control path being CONTROL_PATH (the composed process is, whatever it carries)."""
    return mode == "realtime" and sched == "fifo" and (role in control_path or
                                                       role == "composed")


def control_path(role_rows):
    """The roles on the control path, from the rows of uav_scenario roles (tab-separated: name,
    executable, required, ticks, meaning, executables, "control" or "-")."""
    return frozenset(r[0] for r in role_rows if len(r) > 6 and r[6] == "control")


class RestartPolicy:
    """What the death of one service of a run means.

    mode: "realtime" or "lockstep"; delay_s: UAV_RESTART_DELAY; master: the role whose end ends
    the run (dynamics, or composed when the composed process hosts it)."""

    def __init__(self, mode, delay_s=0.0, master="dynamics", max_restarts=MAX_RESTARTS):
        if mode not in ("realtime", "lockstep"):
            raise ValueError("mode %r: realtime or lockstep" % mode)
        if delay_s < 0:
            raise ValueError("restart delay %r s is negative" % delay_s)
        self.mode, self.delay_s, self.master = mode, delay_s, master
        self.max_restarts = max_restarts

    def restartable(self, role):
        return self.mode == "realtime" and role not in NEVER_RESTARTED and role != self.master

    def on_exit(self, role, status, restarts, run_ended):
        """ROLE's process ended with STATUS (exit code, or 128 + signal), after RESTARTS restarts
        of it, RUN_ENDED telling whether the master had ended already.

        Any status but 0 is a failure (a signal too: 128 + its number). Realtime: a service that
        dies mid-flight is the failsafe's business (the vehicle holds, then lands), so it is
        restarted after the delay, at most max_restarts times; the master, the recorder and the
        composed process are not. Lockstep: every service answers every tick, so a death stops
        the run. The viewer only watches: its death never stops the run, but fails it at the
        end. After the end of the run nothing is restarted."""
        if role == "viewer":
            return Decision(FINISHED if status == 0 else NOTED,
                            why="" if status == 0 else "the viewer died")
        if status == 0:
            return Decision(FINISHED)
        if run_ended:
            return Decision(FAILED, why="failed after the end of the run")
        if self.mode == "lockstep":
            return Decision(FAILED, why="a lockstep run cannot go on without %s" % role)
        if not self.restartable(role):
            return Decision(FAILED, why="%s is not restarted" % role)
        if restarts >= self.max_restarts:
            return Decision(FAILED, why="%s died after %d restarts" % (role, restarts))
        return Decision(RESTART, self.delay_s, "restart %d of %d" % (restarts + 1,
                                                                     self.max_restarts))


def run_status(failures, viewer_status, discovery_died, verdict, interrupted):
    """The exit status of a run.

    failures: how many services failed or had to be stopped (not counting those stopped because
    another failed, nor those stopped by an interrupt); viewer_status: the viewer's exit status
    or None; discovery_died: whether the discovery server of --hosts exited during the run;
    verdict: metrics.json's "verdict" ("crashed", another, None when there is none, or
    "unreadable"); interrupted: whether a signal stopped the run.

    An interrupt is the run's result whatever else happened (130, stable: the run is cut short);
    then any failure is 1; else a crash is 3; else 0."""
    if interrupted:
        return EXIT_INTERRUPTED
    if failures or (viewer_status not in (None, 0)) or discovery_died or verdict == "unreadable":
        return EXIT_FAILED
    if verdict == "crashed":
        return EXIT_CRASHED
    return EXIT_OK
