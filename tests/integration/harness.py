"""Helpers for the integration tests: run deploy/run.sh as a user would, read a run directory."""
import csv
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
RUN_SH = os.path.join(ROOT, "deploy", "run.sh")
SCENARIOS = os.path.join(ROOT, "deploy", "scenarios")
# The directory of the executables under test: ctest sets UAV_BIN to the build tree's bin/.
BIN = os.path.abspath(os.environ.get("UAV_BIN") or os.path.join(ROOT, "build", "bin"))


def domain():
    """The DDS domain of this test (ctest sets UAV_TEST_DOMAIN, one per test)."""
    return int(os.environ.get("UAV_TEST_DOMAIN", "42"))


def scratch(prefix):
    return tempfile.mkdtemp(prefix="uav-" + prefix + "-")


def derived_scenario(base, path, replace):
    """Writes a copy of deploy/scenarios/BASE.yaml with `replace` = [(old, new), ...] applied."""
    with open(os.path.join(SCENARIOS, base + ".yaml")) as f:
        text = f.read()
    for old, new in replace:
        if old not in text:
            raise AssertionError("%s.yaml has no '%s' to replace" % (base, old))
        text = text.replace(old, new)
    with open(path, "w") as f:
        f.write(text)
    return path


def run(scenario, out, *extra, timeout=600, check=True, run_id=None):
    """deploy/run.sh SCENARIO --out OUT --domain D --bin BIN --no-build EXTRA...; returns
    CompletedProcess. run_id names the run (its DDS partition), else run.sh makes one."""
    cmd = [RUN_SH, scenario, "--out", out, "--domain", str(domain()), "--bin", BIN, "--no-build",
           *extra]
    env = dict(os.environ)
    env.pop("UAV_RUN_ID", None)
    if run_id:
        env["UAV_RUN_ID"] = run_id
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                       timeout=timeout, env=env)
    if check and p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        for log in sorted(os.listdir(os.path.join(out, "logs"))) if os.path.isdir(
                os.path.join(out, "logs")) else []:
            with open(os.path.join(out, "logs", log)) as f:
                sys.stderr.write("--- %s\n%s\n" % (log, f.read()[-3000:]))
        raise AssertionError("run.sh %s exited %d" % (scenario, p.returncode))
    return p


def alive(pid):
    """Whether process `pid` runs (a zombie, gone for our purpose once reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def metrics(out):
    with open(os.path.join(out, "metrics.json")) as f:
        return json.load(f)


def rows(out, name):
    with open(os.path.join(out, name)) as f:
        return list(csv.DictReader(f))


# Node.js packages of a test (npm), beside the build tree's bin/: installed once, kept between runs.
NPM_NETWORK_ERRORS = ("ENOTFOUND", "EAI_AGAIN", "ETIMEDOUT", "ECONNREFUSED", "ECONNRESET",
                      "ENETUNREACH", "EHOSTUNREACH", "network", "proxy")


def node_dir(name):
    return os.path.join(os.path.dirname(BIN), "test-node", name)


def npm_version(directory, package):
    """The installed version of `package` under `directory` ("" when it is not there)."""
    import json
    try:
        with open(os.path.join(directory, "node_modules", package, "package.json")) as f:
            return json.load(f).get("version", "")
    except (OSError, ValueError):
        return ""


def ensure_npm_packages(test, directory, packages):
    """Installs `packages` ("name@version", the version a prefix of what must be installed)
    into `directory` unless they are there; skips the test when npm cannot reach its registry,
    fails on any other npm error or a version that does not match."""
    import shutil
    wanted = [p.rsplit("@", 1) for p in packages]
    if all(npm_version(directory, n).startswith(v + ".") for n, v in wanted):
        return
    npm = shutil.which("npm")
    if npm is None:
        test.fail("npm is not installed: deploy/install-deps.sh --tests installs nodejs and npm")
    os.makedirs(directory, exist_ok=True)
    p = subprocess.run([npm, "install", "--prefix", directory, "--no-audit", "--no-fund",
                        *packages], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                       timeout=600)
    if p.returncode != 0:
        why = [l for l in p.stdout.splitlines() if any(e in l for e in NPM_NETWORK_ERRORS)]
        if why:
            test.skipTest("npm cannot reach its registry to install %s: %s" % (
                " ".join(packages), why[0].strip()))
        test.fail("npm install %s failed:\n%s" % (" ".join(packages), p.stdout))
    for n, v in wanted:
        if not npm_version(directory, n).startswith(v + "."):
            test.fail("npm installed %s %r, not %s" % (n, npm_version(directory, n), v))
