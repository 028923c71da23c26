"""The report page of a run (tools/report, written by run.sh): a short lockstep run leaves
report.html holding the verdict, the metrics, the figures, the failsafe stages, the events, the
log warnings and the scenario; headless Chromium renders it, and the screenshot shows the page
(not a blank or an error page): mostly white with dark text, the green "ok" badge at the top,
and the figures' colours further down."""
import os
import struct
import subprocess
import sys
import unittest
import zlib

import harness

CHROMIUM = os.environ.get("UAV_CHROMIUM", "/usr/bin/chromium")


def screenshot(page, png, height):
    subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    "--screenshot=" + png, "--window-size=1200,%d" % height,
                    "file://" + page], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                   timeout=120, check=True)


def read_png(path):
    """(width, height, rows of (r, g, b) tuples) of an 8-bit RGB or RGBA, non-interlaced PNG
    (what Chromium writes), decoded with the standard library only."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, colour, _, _, interlace = ihdr
    assert depth == 8 and colour in (2, 6) and interlace == 0, ihdr
    bpp = 3 if colour == 2 else 4
    raw = zlib.decompress(idat)
    stride = width * bpp
    rows, prev = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * bpp:x * bpp + 3]) for x in range(width)])
        prev = line
    return width, height, rows


def near(p, rgb, tol=15):
    return all(abs(p[i] - rgb[i]) <= tol for i in range(3))


class Report(unittest.TestCase):
    def test_a_run_has_a_report_page_that_renders(self):
        if not os.access(CHROMIUM, os.X_OK):
            self.fail("%s is not an executable: deploy/install-deps.sh --tests installs chromium"
                      % CHROMIUM)
        work = harness.scratch("report")
        out = os.path.join(work, "run")
        p = harness.run(os.path.join(harness.SCENARIOS, "scenario1_sine.yaml"), out,
                        "--duration", "8")
        self.assertIn("report: %s/report.html" % out, p.stdout)
        page = os.path.join(out, "report.html")
        with open(page) as f:
            text = f.read()
        for part in ("Metrics", "distance_rms_error_m", "Figures", "data:image/png;base64",
                     "Failsafe stages", "follow", "Events", "completed 800 ticks",
                     "Warnings and errors in the logs", "Scenario", "duration_s: 8"):
            self.assertIn(part, text)
        png = os.path.join(work, "report.png")
        screenshot(page, png, 3000)
        w, h, rows = read_png(png)
        pixels = [p for row in rows[::2] for p in row[::2]]  # every fourth pixel is plenty
        white = sum(1 for p in pixels if min(p) > 242) / len(pixels)
        dark = sum(1 for p in pixels if max(p) < 77) / len(pixels)
        # the verdict badge, #2e7d32, in the top tenth; matplotlib's tab:blue (the vehicle)
        green = sum(1 for row in rows[:h // 10] for p in row if near(p, (46, 125, 50)))
        blue = sum(1 for p in pixels if near(p, (31, 119, 180)))
        self.assertGreater(white, 0.5)
        self.assertGreater(dark, 0.002)
        self.assertGreater(green, 500)
        self.assertGreater(blue, 100)


class Overrides(unittest.TestCase):
    def test_overrides_are_checked_as_the_file_is_and_csv_can_be_off(self):
        work = harness.scratch("overrides")
        scenario = os.path.join(harness.SCENARIOS, "scenario1_line.yaml")
        # A key that does not exist, a value of the wrong kind, a duration within settle: each
        # refused before any service starts, naming the key.
        for args, expected in ((["--set", "controller.heigt=1.0"], "controller.heigt: unknown key"),
                               (["--set", "vehicle.mass_kg=heavy"], "vehicle.mass_kg: expected a number"),
                               (["--duration", "3"], "run.duration_s = 3 must be longer"),
                               (["--set", "massy"], "expected SECTION.KEY=VALUE")):
            out = os.path.join(work, "bad")
            p = harness.run(scenario, out, *args, check=False)
            self.assertEqual(p.returncode, 2, p.stdout + p.stderr)
            self.assertIn(expected, p.stderr)
            self.assertFalse(os.path.exists(os.path.join(out, "logs")))
        # A run of 7 s at 1.0 m without CSVs: the MCAP, the metrics and the page, no figures.
        out = os.path.join(work, "run")
        p = harness.run(scenario, out, "--duration", "7", "--set", "run.csv=false",
                        "--set", "controller.height=1.0")
        files = sorted(os.listdir(out))
        print("run.csv off:", files)
        self.assertIn("figures: none (run.csv is off", p.stdout)
        self.assertEqual([f for f in files if f.endswith(".csv")],
                         ["services.csv", "target_path.csv"])
        self.assertIn("run.mcap", files)
        m = harness.metrics(out)
        self.assertEqual(m["sim_time_s"], 7)
        self.assertEqual(m["samples_received"]["vehicle/state"], 700)
        self.assertLess(m["altitude_max_error_m"], 0.05)  # it flew at the overridden height
        with open(os.path.join(out, "scenario.yaml")) as f:
            kept = f.read()
        self.assertIn("csv: false", kept)
        self.assertIn("height: 1.0", kept)
        self.assertIn("name: scenario1_line", kept)
        self.assertEqual(m["scenario"], "scenario1_line")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
