"""Open a page in headless Chromium and report what a reader would see: console errors, a full-page
screenshot, and where each image landed and whether it loaded.

Chromium is driven through its DevTools protocol over --remote-debugging-pipe (JSON messages ending
in NUL on file descriptors 3 and 4), so no websocket library and no port are needed. Every wait has
a deadline: a browser that hangs fails the test with what it was waiting for.
"""
from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass

WIDTH = 1100          # CSS pixels of the window; the device scale is 1, so screenshot pixels are CSS pixels
TIMEOUT = 60.0        # seconds for any one answer of the browser

# each image's content box (inside its border) in page coordinates
IMAGES = """JSON.stringify([...document.images].map(i => {
  const r = i.getBoundingClientRect();
  return {id: (i.closest('figure') || i).id || '', x: r.left + i.clientLeft + window.scrollX,
          y: r.top + i.clientTop + window.scrollY, width: i.clientWidth, height: i.clientHeight,
          complete: i.complete, natural: i.naturalWidth};
}))"""


class BrowserError(RuntimeError):
    pass


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@dataclass
class Page:
    errors: list[str]          # console errors, uncaught exceptions, failed loads
    screenshot: bytes          # PNG of the whole page
    images: list[dict]         # per <img>: id (its figure's), x, y, width, height, complete, natural
    height: int = 0


class _Pipe:
    """The browser's end of the protocol: send(method, params) -> result; events are kept."""

    def __init__(self, proc, out_fd: int, in_fd: int):
        self.proc, self.out_fd, self.in_fd = proc, out_fd, in_fd
        self.buffer, self.events, self.next_id = b"", [], 0

    def _message(self, deadline: float, waiting_for: str) -> dict:
        while b"\0" not in self.buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError(f"no answer from chromium within {TIMEOUT} s while waiting for {waiting_for}")
            ready, _, _ = select.select([self.in_fd], [], [], left)
            if ready:
                chunk = os.read(self.in_fd, 1 << 20)
                if not chunk:
                    raise BrowserError(f"chromium closed its pipe while we waited for {waiting_for} "
                                       f"(exit status {self.proc.poll()})")
                self.buffer += chunk
        text, _, self.buffer = self.buffer.partition(b"\0")
        return json.loads(text)

    def send(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.out_fd, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + TIMEOUT
        while True:
            m = self._message(deadline, method)
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise BrowserError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_for(self, method: str, session: str) -> dict:
        deadline = time.monotonic() + TIMEOUT
        for m in self.events:
            if m.get("method") == method and m.get("sessionId") == session:
                return m
        while True:
            m = self._message(deadline, method)
            self.events.append(m)
            if m.get("method") == method and m.get("sessionId") == session:
                return m


def _errors(events: list[dict]) -> list[str]:
    out = []
    for m in events:
        method, p = m.get("method"), m.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console." + p["type"] + ": " + " ".join(str(a.get("value", a.get("description", "")))
                                                                for a in p.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            d = p.get("exceptionDetails", {})
            out.append("exception: " + str(d.get("exception", {}).get("description", d.get("text", ""))))
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            e = p["entry"]
            out.append(f"{e.get('source', 'log')}: {e.get('text', '')} {e.get('url', '')}".strip())
    return out


def open_page(url: str) -> Page:
    """Load `url` (file:// or data:) in a fresh headless Chromium and read it back; BrowserError if it cannot."""
    exe = chromium()
    if exe is None:
        raise BrowserError("chromium is not installed; scripts/setup.sh installs it when run as root")
    to_browser, from_browser = os.pipe(), os.pipe()
    profile = tempfile.mkdtemp(prefix="quadload_chromium_")
    args = [exe, "--headless", "--remote-debugging-pipe", "--disable-gpu", "--no-first-run", "--no-default-browser-check",
            "--hide-scrollbars", "--disable-extensions", "--disable-dev-shm-usage", f"--user-data-dir={profile}",
            f"--window-size={WIDTH},800"]
    if os.geteuid() == 0:
        args.append("--no-sandbox")   # Chromium refuses to start its sandbox as root

    def wire():   # the browser reads commands on fd 3 and writes answers on fd 4
        os.dup2(to_browser[0], 3)
        os.dup2(from_browser[1], 4)

    # pass_fds keeps 3 and 4 open: the child closes every other descriptor after wire() has run
    proc = subprocess.Popen(args + ["about:blank"], preexec_fn=wire, pass_fds=(3, 4),
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    os.close(to_browser[0])
    os.close(from_browser[1])
    pipe = _Pipe(proc, to_browser[1], from_browser[0])
    try:
        return _read_page(pipe, url)
    finally:
        try:
            pipe.send("Browser.close")
        except (BrowserError, OSError):
            pass
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        os.close(to_browser[1])
        os.close(from_browser[0])
        proc.stderr.close()
        shutil.rmtree(profile, ignore_errors=True)


def _read_page(pipe: _Pipe, url: str) -> Page:
    target = pipe.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = pipe.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    for domain in ("Page", "Runtime", "Log"):
        pipe.send(f"{domain}.enable", session=session)
    pipe.send("Emulation.setDeviceMetricsOverride", {"width": WIDTH, "height": 800, "deviceScaleFactor": 1,
                                                     "mobile": False}, session)
    pipe.events.clear()   # what about:blank said is not the page's
    nav = pipe.send("Page.navigate", {"url": url}, session)
    if nav.get("errorText"):
        raise BrowserError(f"{url}: {nav['errorText']}")
    pipe.wait_for("Page.loadEventFired", session)

    def evaluate(expression: str):
        r = pipe.send("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session)
        return r["result"].get("value")

    height = int(evaluate("document.documentElement.scrollHeight"))
    images = json.loads(evaluate(IMAGES))
    shot = pipe.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True,
                                                "clip": {"x": 0, "y": 0, "width": WIDTH, "height": height, "scale": 1}},
                     session)
    return Page(_errors(pipe.events), base64.b64decode(shot["data"]), images, height)
