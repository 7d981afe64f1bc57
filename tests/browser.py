"""Headless Chromium (Debian's `chromium`) driven over the DevTools
protocol: load a page, wait for it to draw, take a screenshot."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

CHROMIUM = next((p for p in (shutil.which("chromium"), shutil.which("chromium-browser")) if p), None)


def screenshot(url: str, out: Path, *, size=(1280, 800), settle: float = 6.0, timeout: float = 90.0,
               ready_js: str = "document.querySelector('canvas') !== null", offline: bool = False,
               shows=None, within: float = 30.0) -> bytes:
    """PNG bytes of `url` once `ready_js` holds and `settle` more seconds
    have passed; also written to `out`. With `shows` (PNG bytes -> bool),
    shots are taken a second apart until one shows it or `within` more
    seconds have passed, and the last is returned: software WebGL on a slow
    machine draws the scene later than on a fast one. `offline`: every
    network request goes to a closed local port, so a page that needs the
    network fails."""
    profile = tempfile.mkdtemp(prefix="tp-chromium-")
    log = open(Path(profile) / "stderr.log", "w+")
    proc = subprocess.Popen(
        [CHROMIUM, "--headless=new", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
         "--no-first-run", "--disable-extensions", "--disable-dev-shm-usage", f"--user-data-dir={profile}",
         f"--window-size={size[0]},{size[1]}", "--remote-debugging-port=0"]
        + (["--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>"] if offline else [])
        + ["about:blank"],
        stdout=subprocess.DEVNULL, stderr=log, text=True)
    try:
        port = _devtools_port(proc, Path(profile) / "stderr.log", timeout)
        page = _page_socket(port, timeout)
        from websockets.sync.client import connect

        with connect(page, max_size=None, open_timeout=timeout) as ws:
            calls = iter(range(1, 1_000_000))

            def call(method, **params):
                n = next(calls)
                ws.send(json.dumps({"id": n, "method": method, "params": params}))
                while True:
                    reply = json.loads(ws.recv(timeout=timeout))
                    if reply.get("id") == n:
                        if "error" in reply:
                            raise RuntimeError(f"{method}: {reply['error']}")
                        return reply.get("result", {})

            call("Emulation.setDeviceMetricsOverride", width=size[0], height=size[1], deviceScaleFactor=1,
                 mobile=False)
            call("Page.navigate", url=url)
            deadline = time.monotonic() + timeout
            while True:
                ready = call("Runtime.evaluate", expression=ready_js, returnByValue=True)
                if ready.get("result", {}).get("value") is True:
                    break
                if time.monotonic() > deadline:
                    raise TimeoutError(f"{url}: not ready after {timeout} s")
                time.sleep(0.5)
            time.sleep(settle)
            png = base64.b64decode(call("Page.captureScreenshot", format="png")["data"])
            give_up = time.monotonic() + within
            while shows is not None and not shows(png) and time.monotonic() < give_up:
                time.sleep(1.0)
                png = base64.b64decode(call("Page.captureScreenshot", format="png")["data"])
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()
        shutil.rmtree(profile, ignore_errors=True)
    out.write_bytes(png)
    return png


def _devtools_port(proc, log: Path, timeout) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = re.search(r"DevTools listening on ws://[^:]+:(\d+)/", log.read_text())
        if m:
            return int(m.group(1))
        if proc.poll() is not None:
            raise RuntimeError(f"chromium exited with {proc.returncode}: {log.read_text()[-2000:]}")
        time.sleep(0.1)
    raise TimeoutError("chromium did not open its DevTools port")


def _page_socket(port, timeout) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=timeout) as r:
            pages = [t for t in json.load(r) if t.get("type") == "page"]
        if pages:
            return pages[0]["webSocketDebuggerUrl"]
        time.sleep(0.2)
    raise TimeoutError("chromium opened no page")
