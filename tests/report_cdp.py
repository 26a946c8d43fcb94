"""A tiny Chrome DevTools Protocol client for the report's browser test (no selenium).

:class:`HeadlessChromium` starts Debian's ``chromium`` headless on a fresh profile with
``--remote-debugging-port=0`` and reads the port from ``DevToolsActivePort``;
:class:`CdpPage` speaks CDP over one page's websocket (``websocket-client``), keeps
every event it receives, and answers commands by id.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import websocket

CHROMIUM = "/usr/bin/chromium"
WS_TIMEOUT = 180.0  #: s a page may take to answer: WebGL in swiftshader on a busy 2-core machine blocks it
#: s a page may take to load and draw (a bound on a failure only: a page that loads ends
#: the wait at once); a report with plotly took 20-85 s under a load average of 4-14
LOAD_TIMEOUT = 180.0
INSTALL_HINT = ("chromium is not installed: run `apt-get update && apt-get install -y chromium` "
                "(as root; `make test` does it) and run the tests again")
FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--no-default-browser-check", "--disable-extensions", "--mute-audio",
    "--disable-features=Translate,MediaRouter,OptimizationHints", "--hide-scrollbars",
    "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
)


def chromium_path() -> str | None:
    """The chromium binary (Debian's package), or None."""
    if Path(CHROMIUM).is_file():
        return CHROMIUM
    return shutil.which("chromium")


class HeadlessChromium:
    """A headless chromium process; :meth:`close` kills it and removes its profile."""

    def __init__(self, binary: str, width: int = 1280, height: int = 900, timeout: float = 20.0) -> None:
        self.profile = Path(tempfile.mkdtemp(prefix="report-chromium-"))
        args = [binary, *FLAGS, f"--user-data-dir={self.profile}", f"--window-size={width},{height}", "about:blank"]
        # chromium puts its singleton socket in $TMPDIR (org.chromium.Chromium.*); a kill
        # leaves it there: inside the profile it goes with the profile (8 left per run)
        env = {**os.environ, "TMPDIR": str(self.profile)}
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
        self.port = self._wait_port(timeout)

    def _wait_port(self, timeout: float) -> int:
        marker = self.profile / "DevToolsActivePort"
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"chromium exited with code {self.proc.returncode} before listening")
            if marker.is_file() and marker.read_text().strip():
                return int(marker.read_text().split()[0])
            time.sleep(0.05)
        raise TimeoutError("chromium did not write DevToolsActivePort in time")

    def page_ws_url(self) -> str:
        """The websocket URL of the first page target."""
        with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/json/list", timeout=5) as r:
            targets = json.load(r)
        return next(t["webSocketDebuggerUrl"] for t in targets if t.get("type") == "page")

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait(timeout=10)
        shutil.rmtree(self.profile, ignore_errors=True)


@dataclass
class CdpPage:
    """CDP over one page websocket."""

    url: str
    events: list[dict[str, Any]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.ws = websocket.create_connection(self.url, timeout=WS_TIMEOUT, suppress_origin=True)
        self._next = 0

    def send(self, method: str, **params: Any) -> dict[str, Any]:
        """Send a command and return its result (events that arrive meanwhile are kept)."""
        self._next += 1
        my_id = self._next
        self.ws.send(json.dumps({"id": my_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my_id:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            if "method" in msg:
                self.events.append(msg)

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        res = self.send("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in res:
            raise RuntimeError(f"{expression}: {res['exceptionDetails'].get('text')}")
        return res["result"].get("value")

    def wait_for(self, expression: str, timeout: float) -> bool:
        """Poll ``expression`` until it is truthy; False on timeout."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                if self.evaluate(expression):
                    return True
            except RuntimeError as exc:  # polled across a navigation: the old document went
                if "context" not in str(exc).lower():
                    raise
            time.sleep(0.1)
        return False

    def navigate(self, url: str, timeout: float = LOAD_TIMEOUT) -> bool:
        """Open ``url`` and wait until that document has loaded; False on timeout.

        Waits for the new document itself: right after ``Page.navigate`` the old one is
        still there, ``complete`` too, and a check run on it passed or failed by chance.
        """
        self.send("Page.navigate", url=url)
        return self.wait_for(f"location.href === {json.dumps(url)} && document.readyState === 'complete'",
                             timeout)

    def close(self) -> None:
        self.ws.close()
