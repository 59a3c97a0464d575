"""Headless Chromium driven over the DevTools protocol, for tests of HTML pages.

Starts Debian's ``chromium`` with a throw-away profile, opens one page, and collects what the
page reported: console errors, uncaught exceptions and the browser's own error log (failed
loads, blocked resources, media decode errors). Used by ``tests/test_report.py``; run it alone
to screenshot a page::

    uv run python tests/chromium.py runs/pickup-bpb-seed0/report.html docs/report.png
"""

from __future__ import annotations

import base64
import itertools
import json
import shutil
import subprocess
import sys
import tempfile
import time
from contextlib import ExitStack
from pathlib import Path
from typing import Any

from websockets.sync.client import connect

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--no-default-browser-check",
         "--mute-audio", "--remote-debugging-port=0")

#: Evaluated in the page: the state of every image and video element.
MEDIA_STATE_JS = """(() => ({
  images: [...document.images].map(i => ({name: i.alt, complete: i.complete, width: i.naturalWidth,
                                          height: i.naturalHeight})),
  videos: [...document.querySelectorAll('video')].map(v => ({readyState: v.readyState,
      error: v.error ? v.error.code : 0, width: v.videoWidth, height: v.videoHeight, duration: v.duration})),
}))()"""


def chromium_path() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


class Chromium:
    """One headless Chromium with one page (a DevTools session on a fresh tab)."""

    def __init__(self, width: int = 1280, height: int = 900, timeout_s: float = 30.0) -> None:
        executable = chromium_path()
        if executable is None:
            raise RuntimeError("Debian's chromium is not installed (apt-get install chromium)")
        self._profile = Path(tempfile.mkdtemp(prefix="heavylift-chromium-"))
        self._log = open(self._profile / "stderr.log", "wb")  # noqa: SIM115 - closed in close()
        self._proc = subprocess.Popen(
            [executable, *FLAGS, f"--user-data-dir={self._profile}", f"--window-size={width},{height}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._log)
        self.timeout_s = timeout_s
        self.events: list[dict[str, Any]] = []
        self._ids = itertools.count(1)
        port_file = self._profile / "DevToolsActivePort"
        deadline = time.monotonic() + timeout_s
        while not (port_file.is_file() and len(port_file.read_text().splitlines()) >= 2):
            if self._proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError(f"chromium did not start its DevTools endpoint: {self.stderr()[-500:]}")
            time.sleep(0.05)
        port, path = port_file.read_text().splitlines()[:2]
        self._stack = ExitStack()
        self._ws = self._stack.enter_context(connect(f"ws://127.0.0.1:{port}{path}", max_size=None,
                                                     open_timeout=timeout_s))
        target = self._call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self._session = self._call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable")
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False})

    def stderr(self) -> str:
        self._log.flush()
        return (self._profile / "stderr.log").read_text(errors="replace")

    def _call(self, method: str, params: dict[str, Any] | None = None, session: str | None = None) -> dict[str, Any]:
        message: dict[str, Any] = {"id": next(self._ids), "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        self._ws.send(json.dumps(message))
        deadline = time.monotonic() + self.timeout_s
        while True:
            reply = json.loads(self._ws.recv(timeout=max(0.1, deadline - time.monotonic())))
            if reply.get("id") == message["id"]:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)

    def call(self, method: str, params: dict[str, Any] | None = None) -> dict[str, Any]:
        """A DevTools command on the page's session."""
        return self._call(method, params, self._session)

    def wait_for_event(self, method: str, timeout_s: float | None = None) -> dict[str, Any]:
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        seen = len(self.events)
        while True:
            for event in self.events[seen:]:
                if event["method"] == method:
                    return event
            seen = len(self.events)
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"no {method} within the timeout")
            try:
                self.events.append(json.loads(self._ws.recv(timeout=left)))
            except TimeoutError:
                raise TimeoutError(f"no {method} within the timeout") from None

    def open(self, path: Path) -> None:
        """Load a local file and wait for its load event."""
        self.events.clear()
        self.call("Page.navigate", {"url": Path(path).resolve().as_uri()})
        self.wait_for_event("Page.loadEventFired")

    def evaluate(self, expression: str, await_promise: bool = False) -> Any:
        result = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                                "awaitPromise": await_promise})
        if "exceptionDetails" in result:
            raise RuntimeError(f"page script failed: {result['exceptionDetails']}")
        return result["result"].get("value")

    def media_state(self, settle_s: float = 20.0) -> dict[str, list[dict[str, Any]]]:
        """The images' and videos' load state, once every one has loaded or failed (or ``settle_s`` passed)."""
        deadline = time.monotonic() + settle_s
        while True:
            state = self.evaluate(MEDIA_STATE_JS)
            settled = all(i["complete"] for i in state["images"]) and all(
                v["readyState"] >= 2 or v["error"] for v in state["videos"])
            if settled or time.monotonic() > deadline:
                return state
            time.sleep(0.1)

    def errors(self) -> list[str]:
        """Console errors, uncaught exceptions and browser error-log entries since :meth:`open`."""
        out = []
        for event in self.events:
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                out.append("console: "
                           + " ".join(str(a.get("value", a.get("description", ""))) for a in params["args"]))
            elif method == "Runtime.exceptionThrown":
                out.append("exception: " + str(params["exceptionDetails"].get("text", "")))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                out.append(f"log: {params['entry'].get('text', '')} {params['entry'].get('url', '')[:80]}")
        return out

    def screenshot(self, path: Path, full_page: bool = False, scale: float = 1.0) -> Path:
        params: dict[str, Any] = {"format": "png", "captureBeyondViewport": full_page}
        metrics = self.call("Page.getLayoutMetrics")
        size = metrics["cssContentSize"] if full_page else metrics["cssLayoutViewport"]
        width = size.get("width", size.get("clientWidth"))
        height = size.get("height", size.get("clientHeight"))
        params["clip"] = {"x": 0, "y": 0, "width": width, "height": height, "scale": scale}
        Path(path).write_bytes(base64.b64decode(self.call("Page.captureScreenshot", params)["data"]))
        return Path(path)

    def close(self) -> None:
        try:
            if hasattr(self, "_stack"):
                self._stack.close()
        finally:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
            self._log.close()
            shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Chromium:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


if __name__ == "__main__":
    page, out = Path(sys.argv[1]), Path(sys.argv[2])
    with Chromium(width=int(sys.argv[3]) if len(sys.argv) > 3 else 1280,
                  height=int(sys.argv[4]) if len(sys.argv) > 4 else 1400) as browser:
        browser.open(page)
        state = browser.media_state()
        # show the video at the lift rather than its first frame
        browser.evaluate("new Promise(done => { const v = document.querySelector('video'); if (!v) return done(0);"
                         " v.addEventListener('seeked', () => done(1), {once: true});"
                         " v.currentTime = v.duration * 0.45; })", await_promise=True)
        deadline = time.monotonic() + 10
        while browser.evaluate("[...document.querySelectorAll('video')].every(v => v.readyState >= 4)") is False:
            if time.monotonic() > deadline:
                break
            time.sleep(0.1)
        time.sleep(1.5)  # the player's controls fade their spinner out
        browser.screenshot(out, scale=float(sys.argv[5]) if len(sys.argv) > 5 else 1.0)
        print(json.dumps(state), browser.errors(), out)
