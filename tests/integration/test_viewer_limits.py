"""The live view against hostile clients: uav_viewer alone (on this test's DDS domain, waiting for
a run that never comes) is probed on both its servers, the page's and the Foxglove one, as an
adversary would, and must stay up and serve:
  - the subscribe message nested 100000 levels deep (200 kB; it crashed the viewer) is answered
    on Foxglove by a status error, and closes a page connection as too big (1009); the viewer
    still serves the page, /state and new Foxglove clients;
  - a message larger than 64 KiB closes its connection (1009); subscriptions past 1024 on one
    connection are refused with a status error;
  - 16 WebSocket connections at once on each server, and every one more, opened together, is
    refused at its handshake (HTTP 503); once they leave, a new one is served;
  - a handshake whose Origin is not a loopback one is refused (403), unless --allow-origin
    names it.
Then deploy/run.sh --view with a viewer that dies during the run (SIGSEGV): run.sh says so,
with its exit status, and exits non-zero."""
import base64
import json
import os
import signal
import socket
import struct
import subprocess
import threading
import time
import unittest
import urllib.request

import harness
from test_viewer import kill_group, read_line, start, wait_for

VIEWER = os.path.join(harness.BIN, "uav_viewer")
SUBPROTOCOL = "foxglove.websocket.v1"
MAX_CLIENTS = 16


class Ws:
    """A WebSocket client for probing: the handshake with chosen headers (its status line is
    kept), masked frames out, frames in."""

    def __init__(self, port, path="/", protocol=None, origin=None, timeout=10.0):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=timeout)
        head = ("GET %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
                "Connection: Upgrade\r\nSec-WebSocket-Key: %s\r\nSec-WebSocket-Version: 13\r\n"
                % (path, port, base64.b64encode(os.urandom(16)).decode()))
        if protocol:
            head += "Sec-WebSocket-Protocol: %s\r\n" % protocol
        if origin:
            head += "Origin: %s\r\n" % origin
        self.sock.sendall((head + "\r\n").encode())
        response = b""
        while b"\r\n\r\n" not in response:
            chunk = self.sock.recv(1)
            if not chunk:
                break
            response += chunk
        self.status = response.split(b"\r\n")[0].decode("latin-1")

    @property
    def open(self):
        return " 101 " in self.status

    def _exact(self, n):
        data = b""
        while len(data) < n:
            chunk = self.sock.recv(n - len(data))
            if not chunk:
                raise ConnectionError("closed")
            data += chunk
        return data

    def frame(self):
        b0, b1 = self._exact(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack("!H", self._exact(2))[0]
        elif n == 127:
            n = struct.unpack("!Q", self._exact(8))[0]
        return b0 & 0x0F, self._exact(n)

    def text(self):
        """The next text message as JSON, skipping binary ones; None on a close."""
        while True:
            opcode, payload = self.frame()
            if opcode == 1:
                return json.loads(payload)
            if opcode == 8:
                return None

    def close_code(self):
        """Reads until the server's close frame; its code."""
        while True:
            opcode, payload = self.frame()
            if opcode == 8:
                return struct.unpack("!H", payload[:2])[0] if len(payload) >= 2 else None

    def send(self, payload):
        data = payload.encode() if isinstance(payload, str) else payload
        n = len(data)
        header = bytes([0x81])
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack("!H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack("!Q", n)
        try:
            self.sock.sendall(header + b"\0\0\0\0" + data)  # an all-zero mask
        except OSError:
            pass  # the server may close before it has read everything

    def close(self):
        self.sock.close()


def deep_subscribe(depth=100000):
    return '{"op":"subscribe","subscriptions":' + "[" * depth + "]" * depth + "}"


def subscribe(first, n, channel=1):
    return json.dumps({"op": "subscribe", "subscriptions": [
        {"id": first + i, "channelId": channel} for i in range(n)]})


def http(port, path, origin=None):
    request = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path))
    if origin:
        request.add_header("Origin", origin)
    try:
        with urllib.request.urlopen(request, timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


class ViewerLimits(unittest.TestCase):
    def setUp(self):
        if not os.access(VIEWER, os.X_OK):
            self.fail("%s is not an executable: build the tree first (uav_viewer)" % VIEWER)

    def start_viewer(self, out, *extra):
        scenario = os.path.join(harness.SCENARIOS, "scenario1_line.yaml")
        self.viewer_err = open(os.path.join(out, "viewer.log"), "w")
        self.viewer = start([VIEWER, "--scenario", scenario, "--domain", str(harness.domain()),
                             "--out", out, "--run-id", "viewer-limits", "--port", "0",
                             "--foxglove-port", "0", *extra],
                            stdout=subprocess.PIPE, stderr=self.viewer_err)
        page = read_line(self.viewer.stdout, 15)
        fox = read_line(self.viewer.stdout, 5)
        self.assertIsNotNone(fox, "uav_viewer printed no addresses within 20 s")
        self.page_port = int(page.rsplit(":", 1)[1].rstrip("/"))
        self.fox_port = int(fox.rsplit(":", 1)[1])

    def stop_viewer(self):
        kill_group(self.viewer)
        self.viewer.stdout.close()
        self.viewer_err.close()

    def assert_alive(self):
        self.assertIsNone(self.viewer.poll(), "the viewer died (status %s), see %s"
                          % (self.viewer.returncode, self.viewer_err.name))

    def assert_serves(self):
        self.assert_alive()
        status, body = http(self.page_port, "/")
        self.assertEqual(status, 200)
        status, body = http(self.page_port, "/state")
        self.assertEqual(status, 200)
        self.assertEqual(json.loads(body)["type"], "snapshot")
        c = Ws(self.fox_port, protocol=SUBPROTOCOL)
        self.assertTrue(c.open, c.status)
        self.assertEqual(c.text()["op"], "serverInfo")
        c.close()

    def test_hostile_clients_are_refused_and_the_viewer_serves_on(self):
        out = harness.scratch("viewer-limits")
        self.start_viewer(out, "--allow-origin", "https://allowed.example")
        try:
            self.deep_and_large(out)
            self.connection_cap(self.fox_port, "/", SUBPROTOCOL)
            self.connection_cap(self.page_port, "/ws", None)
            self.origins()
            self.assert_serves()
        finally:
            self.stop_viewer()

    def deep_and_large(self, out):
        # The message that crashed the viewer, three times (it did, three times out of three).
        for _ in range(3):
            c = Ws(self.fox_port, protocol=SUBPROTOCOL)
            self.assertTrue(c.open, c.status)
            self.assertEqual(c.text()["op"], "serverInfo")
            self.assertEqual(c.text()["op"], "advertise")
            c.send(deep_subscribe())
            # 200 kB is past the 64 KiB limit: closed as too big, unread.
            self.assertEqual(c.close_code(), 1009)
            c.close()
            self.assert_alive()
        # Under 64 KiB, 30000 levels deep: refused unparsed by a status error, and the
        # connection goes on.
        c = Ws(self.fox_port, protocol=SUBPROTOCOL)
        c.text(), c.text()
        c.send(deep_subscribe(30000))
        status = c.text()
        self.assertEqual(status["op"], "status")
        self.assertEqual(status["level"], 2)
        self.assertIn("nested deeper than 64", status["message"])
        # Past 1024 subscriptions: the rest refused (4 million on one connection held 497 MB);
        # 100000 in one message (3 MB): closed.
        c.send(subscribe(0, 2000))
        c.send(subscribe(2000, 2000))
        messages = [c.text()["message"], c.text()["message"]]
        self.assertIn("at most 1024 subscriptions per connection: 976 refused", messages[0])
        self.assertIn("at most 1024 subscriptions per connection: 2000 refused", messages[1])
        c.send(subscribe(10 ** 6, 100000))
        self.assertEqual(c.close_code(), 1009)
        c.close()
        # The page takes no messages: the deep one closes its connection too.
        p = Ws(self.page_port, path="/ws")
        self.assertTrue(p.open, p.status)
        self.assertEqual(p.text()["type"], "snapshot")
        p.send(deep_subscribe())
        self.assertEqual(p.close_code(), 1009)
        p.close()
        self.assert_serves()

    def connection_cap(self, port, path, protocol):
        held = [Ws(port, path=path, protocol=protocol) for _ in range(MAX_CLIENTS)]
        for c in held:
            self.assertTrue(c.open, c.status)
        # 40 more at once: every one refused at its handshake, promptly.
        statuses = [None] * 40

        def one(i):
            try:
                w = Ws(port, path=path, protocol=protocol)
                statuses[i] = w.status
                w.close()
            except OSError as e:
                statuses[i] = repr(e)
        threads = [threading.Thread(target=one, args=(i,)) for i in range(len(statuses))]
        started = time.monotonic()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        self.assertEqual([s for s in statuses if " 503 " not in s + " "], [],
                         "port %d: every connection past %d is refused with 503"
                         % (port, MAX_CLIENTS))
        self.assertLess(time.monotonic() - started, 30)
        for c in held:
            self.assertTrue(c.open)
            c.close()
        # Once they left, new clients are served again.
        wait_for("a connection after the others left",
                 lambda: Ws(port, path=path, protocol=protocol).open, 20)

    def origins(self):
        for port, path, protocol in ((self.fox_port, "/", SUBPROTOCOL),
                                     (self.page_port, "/ws", None)):
            for origin in ("https://evil.example", "http://127.0.0.1.evil.example", "null"):
                w = Ws(port, path=path, protocol=protocol, origin=origin)
                self.assertIn(" 403 ", w.status, "%s on port %d" % (origin, port))
                w.close()
            for origin in ("http://127.0.0.1:%d" % self.page_port, "http://localhost:3000",
                           "https://allowed.example"):
                w = Ws(port, path=path, protocol=protocol, origin=origin)
                self.assertTrue(w.open, "%s on port %d: %s" % (origin, port, w.status))
                w.close()
        self.assertEqual(http(self.page_port, "/state", "https://evil.example")[0], 403)

    def test_run_sh_reports_a_viewer_that_died(self):
        out = harness.scratch("viewer-died")
        cmd = [harness.RUN_SH, "scenario1_line", "--out", out, "--domain", str(harness.domain()),
               "--bin", harness.BIN, "--no-build", "--no-figures", "--view",
               "--set", "run.mode=realtime", "--duration", "8"]
        env = dict(os.environ)
        env.pop("UAV_RUN_ID", None)
        run = start(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
        try:
            pid = None
            deadline = time.monotonic() + 60
            while pid is None and time.monotonic() < deadline:
                line = read_line(run.stdout, 60)
                if line is None:
                    break
                if line.startswith("  viewer: ") and "(pid " in line:
                    pid = int(line.rsplit("(pid ", 1)[1].rstrip(")"))
            self.assertIsNotNone(pid, "run.sh --view printed no viewer pid")
            os.kill(pid, signal.SIGSEGV)
            stdout, stderr = run.communicate(timeout=120)
        finally:
            kill_group(run)
        stderr = stderr.decode()
        self.assertNotEqual(run.returncode, 0, stderr)
        self.assertRegex(stderr, r"run\.sh: the viewer \(uav_viewer\) died with exit status 139 "
                                 r"\(signal 11\)")
        # The run itself flew to its end.
        self.assertEqual(harness.metrics(out)["verdict"], "ok")


if __name__ == "__main__":
    unittest.main()
