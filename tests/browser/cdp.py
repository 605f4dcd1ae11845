"""A headless Chromium driven over the DevTools protocol (a websocket; tornado's client), for page tests.

Just enough of the protocol: open a file, collect console errors and uncaught exceptions, evaluate
JavaScript, take a PNG screenshot. Chromium is Debian's `chromium` (make test installs it when absent).
"""

import asyncio
import base64
import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

from tornado.websocket import websocket_connect

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
START_TIMEOUT_S = 30.0


def browser_path() -> str | None:
    """The first Chromium on PATH, else None."""
    return next((p for p in map(shutil.which, BROWSERS) if p), None)


class Chromium:
    """with Chromium() as b: b.open(path); b.evaluate(js); b.screenshot(); b.errors."""

    def __init__(self, width: int = 1200, height: int = 700):
        self.size = (width, height)
        self.errors: list[str] = []
        self._id = 0

    def __enter__(self):
        self._profile = tempfile.TemporaryDirectory(ignore_cleanup_errors=True)
        args = [browser_path(), "--headless", "--no-sandbox", "--disable-gpu", "--remote-debugging-port=0"]
        args += [f"--user-data-dir={self._profile.name}", f"--window-size={self.size[0]},{self.size[1]}"]
        self._proc = subprocess.Popen(
            [*args, "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
        )
        try:
            self._connect()
        except BaseException:
            self._stop()
            raise
        return self

    def _connect(self) -> None:
        port = self._port(Path(self._profile.name) / "DevToolsActivePort")
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list") as response:
            page = next(t for t in json.load(response) if t["type"] == "page")
        self._loop = asyncio.new_event_loop()
        self._ws = self._run(lambda: websocket_connect(page["webSocketDebuggerUrl"]))
        for method in ("Page.enable", "Runtime.enable", "Log.enable"):
            self.call(method)

    def __exit__(self, *exc):
        self._ws.close()
        self._loop.close()
        self._stop()

    def _stop(self) -> None:
        self._proc.terminate()
        self._proc.wait(timeout=10)
        for _ in range(50):  # Chromium's helper processes may write to the profile a moment after it exits
            try:
                shutil.rmtree(self._profile.name)
                break
            except FileNotFoundError:
                break
            except OSError:
                time.sleep(0.1)
        self._profile.cleanup()

    def _run(self, start):
        """start() (a tornado call returning a future) on this browser's event loop, and its result."""

        async def wait():
            return await start()

        return self._loop.run_until_complete(wait())

    def _port(self, active: Path) -> int:
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if active.is_file() and active.read_text().strip():
                return int(active.read_text().split()[0])
            time.sleep(0.1)
        raise RuntimeError("chromium did not open its DevTools port")

    def call(self, method: str, **params) -> dict:
        """Send one command and return its result (events meanwhile are checked for errors)."""
        self._id += 1
        message = json.dumps({"id": self._id, "method": method, "params": params})
        self._run(lambda: self._ws.write_message(message))
        while True:
            reply = json.loads(self._run(self._ws.read_message))
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._event(reply)

    def _event(self, event: dict) -> None:
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.exceptionThrown":
            self.errors.append(
                params["exceptionDetails"].get("exception", {}).get("description", "exception")
            )
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            self.errors.append(" ".join(str(a.get("value", a.get("description"))) for a in params["args"]))
        elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
            self.errors.append(params["entry"].get("text", "log error"))

    def open(self, path: Path) -> None:
        """Load a local file and wait until it has loaded."""
        self.call("Page.navigate", url=Path(path).resolve().as_uri())
        self.wait_for("document.readyState === 'complete'")

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"evaluate {expression!r}: {result['exceptionDetails'].get('text')}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout_s: float = 30.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not self.evaluate(expression):
            if time.monotonic() > deadline:
                raise TimeoutError(f"page: {expression} not true after {timeout_s} s")
            time.sleep(0.1)

    def screenshot(self) -> bytes:
        """The page as PNG bytes."""
        return base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
