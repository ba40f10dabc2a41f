"""Graph tier: each run's ``report.html`` renders in a real browser with no console errors.

One short run (as test_recording's) writes its report; headless Chromium (Debian's
``chromium`` package; .ci/run installs it) opens the file with the network off, driven
over the Chrome DevTools Protocol: every console message of level error or warning and
every uncaught exception fails the test, the page must report its plots and frames
drawn, the 3-D canvas must show the film, and the test takes a screenshot (the README's
``docs/figures/report.png``; ``SAIL_REPORT_SCREENSHOT=PATH`` writes it there).
"""

import base64
import contextlib
import itertools
import json
import math
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest
import yaml
from websockets.sync.client import connect

from sail_bringup import run_scenario
from sail_tools import report as report_module
from sail_tools.recording import read_messages

SCENARIO = {
    "name": "report_check", "model": "multibody", "with_flywheel": True,
    "control_period_s": 2.0,
    "goal": {"target": "turn_angle", "turn_angle_rad": 0.1, "strategy": "closed_loop",
             "sector_angle_rad": "pi"},
}
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FILM_PIXELS_MIN = 0.05       # share of the 3-D canvas the film and axes cover, at least


class DevTools:
    """A minimal Chrome DevTools Protocol client over one page session."""

    def __init__(self, ws_url: str):
        self.stack = contextlib.ExitStack()
        self.ws = self.stack.enter_context(connect(ws_url, max_size=None, open_timeout=10))
        self.ids = itertools.count(1)
        self.events = []
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget",
                                 {"targetId": target, "flatten": True})["sessionId"]

    def call(self, method, params=None, session=True, timeout_s=30.0):
        msg_id = next(self.ids)
        msg = {"id": msg_id, "method": method, "params": params or {}}
        if session and getattr(self, "session", None):
            msg["sessionId"] = self.session
        self.ws.send(json.dumps(msg))
        deadline = time.monotonic() + timeout_s
        while True:
            reply = json.loads(self.ws.recv(timeout=max(0.1, deadline - time.monotonic())))
            if reply.get("id") == msg_id:
                assert "error" not in reply, (method, reply["error"])
                return reply.get("result", {})
            self.events.append(reply)

    def evaluate(self, expression):
        result = self.call("Runtime.evaluate", {"expression": expression,
                                                "returnByValue": True})
        assert "exceptionDetails" not in result, result
        return result["result"].get("value")

    def problems(self) -> list:
        self.call("Runtime.evaluate", {"expression": "0"})   # reads the events queued so far
        out = []
        for e in self.events:
            method, params = e.get("method"), e.get("params", {})
            if method == "Runtime.exceptionThrown":
                out.append(params["exceptionDetails"].get("text", "exception"))
            elif method == "Runtime.consoleAPICalled" and params["type"] in ("error",
                                                                             "warning"):
                out.append(f"console.{params['type']}: {params['args']}")
            elif method == "Log.entryAdded" and params["entry"]["level"] in ("error",
                                                                           "warning"):
                out.append(f"log {params['entry']['level']}: {params['entry']['text']}")
        return out


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    base = tmp_path_factory.mktemp("report")
    scenario = base / "report_check.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    out = base / "run"
    assert run_scenario.main([str(scenario), "--quiet", "--output", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["report"] == str(out / "report.html")
    return Path(summary["report"]), summary


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("no chromium: .ci/run installs Debian's chromium package")
        pytest.skip("no chromium (apt-get install chromium)")
    profile = tmp_path_factory.mktemp("chromium")
    proc = subprocess.Popen([CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu",
                             "--remote-debugging-port=0", f"--user-data-dir={profile}",
                             "--no-first-run", "--hide-scrollbars", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    port_file = profile / "DevToolsActivePort"
    deadline = time.monotonic() + 30
    while not (port_file.exists() and len(port_file.read_text().split()) == 2):
        assert proc.poll() is None and time.monotonic() < deadline, "chromium did not start"
        time.sleep(0.1)
    port, path = port_file.read_text().split()
    tools = DevTools(f"ws://127.0.0.1:{port}{path}")
    yield tools
    tools.stack.close()
    proc.terminate()
    proc.wait(timeout=20)


def test_the_report_is_one_file_that_needs_no_network(report):
    path, _summary = report
    page = path.read_text()
    for marker in ("http://", "https://", "<link", "src="):
        assert marker not in page.split('<script id="data"')[0], marker
    assert page.count("<script") == 2          # the data and the inlined script


def test_the_report_renders_in_chromium_without_console_errors(report, browser, tmp_path):
    path, summary = report
    browser.call("Network.enable")
    browser.call("Network.emulateNetworkConditions", {"offline": True, "latency": 0,
                                                      "downloadThroughput": -1,
                                                      "uploadThroughput": -1})
    for domain in ("Runtime.enable", "Log.enable", "Page.enable"):
        browser.call(domain)
    browser.call("Emulation.setDeviceMetricsOverride", {"width": 1280, "height": 1400,
                                                        "deviceScaleFactor": 1,
                                                        "mobile": False})
    browser.call("Page.navigate", {"url": path.as_uri()})
    deadline = time.monotonic() + 30
    ready = None
    while ready is None and time.monotonic() < deadline:
        ready = browser.evaluate("window.reportReady || null")
        time.sleep(0.2)
    assert ready is not None, browser.problems()
    time.sleep(1.0)                             # a few animation frames
    assert browser.problems() == []
    # A frame for each recorded state (every period's, and inside a schedule one every
    # schedule_state_period_s and at its end: 96 here), each with the pattern of the
    # applied report that holds it; the last state may come after the last report. (A
    # lockstep plant that waits publishes its state again: one instant, one frame.)
    # Beyond MAX_FRAMES, every step-th of them (and the last).
    states = len({(m.header.stamp.sec, m.header.stamp.nanosec) for _, _, m in
                  read_messages(path.parent / "recording.mcap", ["/sail_state"])})
    step = math.ceil(states / report_module.MAX_FRAMES)
    assert ready["charts"] >= 8
    assert math.ceil((states - 1) / step) <= ready["frames"] <= math.ceil(states / step) + 1
    assert ready["frames"] > 50
    rows = browser.evaluate("[...document.querySelectorAll('#summary-table tr')]"
                            ".map(r => [r.cells[0].textContent, r.cells[1].textContent])")
    assert dict(rows)["turn time"] == f"{summary['turn_time_s']:.2f} s"
    assert dict(rows)["result"] == "NONE"
    # The 3-D canvas shows the film and the axes: pixels that are not the background.
    covered = browser.evaluate("""(() => {
        const c = document.getElementById('scene');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let n = 0;
        for (let i = 0; i < d.length; i += 4)
            if (Math.abs(d[i] - 13) + Math.abs(d[i + 1] - 17) + Math.abs(d[i + 2] - 23) > 30) n++;
        return n / (c.width * c.height);
    })()""")
    assert covered > FILM_PIXELS_MIN
    shot = browser.call("Page.captureScreenshot", {"format": "png"})
    image = base64.b64decode(shot["data"])
    assert image[:8] == b"\x89PNG\r\n\x1a\n"
    out = Path(os.environ.get("SAIL_REPORT_SCREENSHOT", tmp_path / "report.png"))
    out.write_bytes(image)
