"""The live view in a real browser: uav_viewer serves the page, headless Chromium shows it while a
realtime run flies, and the page's own state (window.uavState) follows the vehicle.

The viewer starts before the run (it must wait for data), on --port 0 (it prints the port it
got). Chromium is driven through the DevTools protocol over its WebSocket, with a minimal
WebSocket client below (stdlib only). Checks: the page's vehicle moves (x by more than 0.5 m in
3 s) and its tick advances; it receives at most 20 states per second; the real-time factor of
a realtime run is near 1; after the end of the run the viewer exits 0 on its own, having pushed
a final state (the page shows ended = true). A screenshot is left in the run directory
(viewer.png). Every process (viewer, run, browser) runs in its own process group, killed at the
end whatever happens."""
import base64
import hashlib
import json
import os
import re
import select
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import unittest
import urllib.request

import harness

CHROMIUM = os.environ.get("UAV_CHROMIUM", "/usr/bin/chromium")
VIEWER = os.path.join(harness.BIN, "uav_viewer")


class WebSocket:
    """A WebSocket client (RFC 6455) just big enough for the DevTools protocol: the opening
    handshake, masked text frames out, text frames in (fragmented or not), ping answered."""

    def __init__(self, url, timeout=30.0):
        m = re.match(r"ws://([^/:]+):(\d+)(/.*)$", url)
        if not m:
            raise ValueError("not a ws:// URL: " + url)
        host, port, path = m.group(1), int(m.group(2)), m.group(3)
        self.sock = socket.create_connection((host, port), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((
            "GET %s HTTP/1.1\r\nHost: %s:%d\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            "Sec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n\r\n" % (path, host, port, key)
        ).encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise ConnectionError("connection closed during the WebSocket handshake")
            head += chunk
        lines = head.decode("latin-1").split("\r\n")
        if " 101 " not in lines[0] + " ":
            raise ConnectionError("WebSocket handshake refused: " + lines[0])
        accept = base64.b64encode(hashlib.sha1(
            (key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11").encode()).digest()).decode()
        headers = {l.split(":", 1)[0].strip().lower(): l.split(":", 1)[1].strip()
                   for l in lines[1:] if ":" in l}
        if headers.get("sec-websocket-accept") != accept:
            raise ConnectionError("bad Sec-WebSocket-Accept")

    def _exact(self, n):
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise ConnectionError("WebSocket closed")
            data += chunk
        return data

    def _send_frame(self, opcode, payload):
        header = bytes([0x80 | opcode])
        n = len(payload)
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack("!Q", n)
        mask = os.urandom(4)  # a client masks every frame
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(header + mask + masked)

    def send_text(self, text):
        self._send_frame(0x1, text.encode())

    def recv_text(self):
        message, started = b"", False
        while True:
            b0, b1 = self._exact(2)
            fin, opcode, n = b0 & 0x80, b0 & 0x0F, b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._exact(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._exact(8))[0]
            mask = self._exact(4) if b1 & 0x80 else None
            payload = self._exact(n)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            if opcode == 0x8:
                raise ConnectionError("WebSocket closed by the peer")
            if opcode == 0x9:
                self._send_frame(0xA, payload)
                continue
            if opcode == 0xA:
                continue
            if opcode in (0x1, 0x2) or (opcode == 0x0 and started):
                message += payload
                started = True
                if fin:
                    return message.decode()

    def close(self):
        try:
            self._send_frame(0x8, b"")
        except OSError:
            pass
        self.sock.close()


class DevTools:
    """One page target of the DevTools protocol."""

    def __init__(self, ws_url):
        self.ws = WebSocket(ws_url)
        self.next_id = 0

    def call(self, method, **params):
        self.next_id += 1
        self.ws.send_text(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            reply = json.loads(self.ws.recv_text())
            if reply.get("id") == self.next_id:  # anything else is an event
                if "error" in reply:
                    raise RuntimeError("%s: %s" % (method, reply["error"]))
                return reply["result"]

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError("%s threw: %s" % (expression, result["exceptionDetails"]))
        return result["result"].get("value")

    def close(self):
        self.ws.close()


def start(cmd, **kwargs):
    """A process in its own group, so that it and everything it starts can be killed at once."""
    return subprocess.Popen(cmd, start_new_session=True, **kwargs)


def group_alive(pgid):
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False


def kill_group(p, grace_s=5.0):
    """SIGTERM to the process group, SIGKILL to what is left after grace_s; reaps the leader."""
    if p is None:
        return
    for sig, wait_s in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 5.0)):
        if not group_alive(p.pid):
            break
        try:
            os.killpg(p.pid, sig)
        except ProcessLookupError:
            break
        deadline = time.monotonic() + wait_s
        while time.monotonic() < deadline:
            p.poll()
            if not group_alive(p.pid):
                break
            time.sleep(0.05)
    try:
        p.wait(timeout=5)
    except subprocess.TimeoutExpired:
        pass


def read_line(stream, timeout_s):
    """One line from a pipe, or None after timeout_s."""
    deadline = time.monotonic() + timeout_s
    line = b""
    fd = stream.fileno()
    while not line.endswith(b"\n"):
        left = deadline - time.monotonic()
        if left <= 0 or not select.select([fd], [], [], left)[0]:
            return None
        chunk = os.read(fd, 1)
        if not chunk:
            return line.decode() or None
        line += chunk
    return line.decode().rstrip("\n")


def wait_for(what, predicate, timeout_s, period_s=0.2):
    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError("timed out after %.0f s waiting for %s" % (timeout_s, what))
        time.sleep(period_s)


class Viewer(unittest.TestCase):
    def setUp(self):
        for exe, hint in ((VIEWER, "build the tree first (uav_viewer)"),
                          (CHROMIUM, "deploy/install-deps.sh --tests installs chromium")):
            if not os.access(exe, os.X_OK):
                self.fail("%s is not an executable: %s" % (exe, hint))

    def test_page_follows_a_realtime_run(self):
        out = harness.scratch("viewer")
        run_dir = os.path.join(out, "run")
        profile = tempfile.mkdtemp(prefix="uav-viewer-browser-")
        scenario = harness.derived_scenario(
            "scenario1_sine", os.path.join(out, "scenario1_sine_realtime.yaml"),
            [("mode: lockstep", "mode: realtime"), ("duration_s: 30.0", "duration_s: 12.0")])
        domain = str(harness.domain())
        viewer = browser = run = page = None
        viewer_err = open(os.path.join(out, "viewer.log"), "w")
        browser_err = open(os.path.join(out, "chromium.log"), "w")
        run_log = open(os.path.join(out, "run.log"), "w")
        t0 = time.monotonic()
        try:
            # The viewer first: it waits for the run.
            viewer = start([VIEWER, "--scenario", scenario, "--domain", domain, "--out", out,
                            "--port", "0", "--foxglove-port", "0"], stdout=subprocess.PIPE,
                           stderr=viewer_err)
            line = read_line(viewer.stdout, 15)
            self.assertIsNotNone(line, "uav_viewer printed no URL within 15 s")
            m = re.fullmatch(r"viewer: (http://127\.0\.0\.1:(\d+)/)", line)
            self.assertIsNotNone(m, "unexpected first line: %r" % line)
            url = m.group(1)
            with urllib.request.urlopen(url, timeout=10) as r:
                html = r.read().decode()
            self.assertIn("<canvas", html)
            self.assertIn("window.uavState", html)

            browser = start([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu",
                             "--disable-quic", "--no-first-run", "--disable-background-networking",
                             "--disable-component-update", "--disable-sync",
                             "--disable-dev-shm-usage", "--disable-crash-reporter",
                             "--window-size=1280,800", "--hide-scrollbars",
                             "--user-data-dir=" + profile, "--remote-debugging-port=0",
                             "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=browser_err)
            active = os.path.join(profile, "DevToolsActivePort")

            def devtools_port():
                if browser.poll() is not None:
                    raise AssertionError("chromium exited with %s" % browser.returncode)
                try:
                    with open(active) as f:
                        lines = f.read().split("\n")
                    return int(lines[0]) if lines[0] else None
                except (OSError, ValueError):
                    return None

            port = wait_for("chromium's DevTools port", devtools_port, 60)

            def page_target():
                try:
                    with urllib.request.urlopen("http://127.0.0.1:%d/json/list" % port,
                                                timeout=5) as r:
                        targets = json.load(r)
                except OSError:
                    return None
                pages = [t for t in targets if t.get("type") == "page"]
                return pages[0]["webSocketDebuggerUrl"] if pages else None

            page = DevTools(wait_for("a page target", page_target, 30))
            page.call("Page.navigate", url=url)
            wait_for("the page to connect to the viewer", lambda: page.evaluate(
                "document.readyState === 'complete' && !!window.uavStats && "
                "window.uavStats.connected && window.uavStats.messages > 0"), 30)
            waiting = json.loads(page.evaluate("JSON.stringify(window.uavState)"))
            self.assertEqual(waiting["type"], "snapshot")  # the first message of a connection

            run = start([harness.RUN_SH, scenario, "--out", run_dir, "--domain", domain,
                         "--no-build"], stdout=run_log, stderr=subprocess.STDOUT)

            def state():
                s = json.loads(page.evaluate("JSON.stringify(window.uavState)") or "null")
                return s if s and s.get("vehicle") and s["tick"] >= 100 else None

            first = wait_for("the page to show the vehicle 1 s into the run", state, 90)
            n1 = page.evaluate("window.uavStats.messages")
            w1 = time.monotonic()
            time.sleep(3.0)
            second = state()
            n2 = page.evaluate("window.uavStats.messages")
            w2 = time.monotonic()
            page.call("Runtime.evaluate", expression="window.uavDraw()")
            shot = page.call("Page.captureScreenshot", format="png")
            with open(os.path.join(out, "viewer.png"), "wb") as f:
                f.write(base64.b64decode(shot["data"]))

            v1, v2 = first["vehicle"], second["vehicle"]
            rate = (n2 - n1) / (w2 - w1)
            print("page: tick %d -> %d, x %.2f -> %.2f m, yaw %.2f rad, distance %.2f m, "
                  "rtf %.2f, %.1f messages/s" % (first["tick"], second["tick"], v1["x"], v2["x"],
                                                 v2["yaw"], second["distance_m"], second["rtf"],
                                                 rate))
            for key in ("x", "y", "yaw", "tick", "time_s"):
                self.assertIn(key, v2)
            self.assertGreater(second["tick"], first["tick"])
            self.assertGreater(v2["tick"], v1["tick"])
            self.assertGreater(second["sim_time_s"], first["sim_time_s"])
            self.assertGreater(abs(v2["x"] - v1["x"]), 0.5, "the vehicle did not move on the page")
            self.assertIsNotNone(second["target"])
            self.assertIsNotNone(second["distance_m"])
            # Realtime: about one simulated second per second (a loaded machine falls behind and
            # catches up, hence the wide band; a lockstep run shows 10 and more).
            self.assertGreater(second["rtf"], 0.3)
            self.assertLess(second["rtf"], 3.0)
            # The throttle: 20 pushes per second at most. Without it a 100 Hz run would push 100+
            # per second; the slack is for messages delayed across the window's edges.
            self.assertLessEqual(rate, 30.0)
            self.assertGreater(rate, 5.0)

            run.wait(timeout=120)
            self.assertEqual(run.returncode, 0, "run.sh failed, see %s" % run_log.name)
            # The viewer leaves by itself on the end marker, after a final push.
            viewer.wait(timeout=20)
            self.assertEqual(viewer.returncode, 0)
            final = json.loads(page.evaluate("JSON.stringify(window.uavState)"))
            self.assertTrue(final["ended"], "no final state with ended = true reached the page")
            self.assertGreaterEqual(final["tick"], 1199)
            self.assertAlmostEqual(harness.metrics(run_dir)["sim_time_s"], 12.0, places=6)
            print("total %.1f s; screenshot %s" % (time.monotonic() - t0,
                                                   os.path.join(out, "viewer.png")))
        finally:
            if page is not None:
                page.close()
            for p in (browser, run, viewer):
                kill_group(p)
            if viewer is not None and viewer.stdout:
                viewer.stdout.close()
            for f in (viewer_err, browser_err, run_log):
                f.close()
            shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
