"""The viewer's screenshots for the docs, taken without a display: the paper's start at
1.5 s tilts under the paper's rule (docs/figures/viewer.png) and under the predictive
policy, whose rollouts the viewer draws (docs/figures/viewer-predictive.png).
`tturt view RUN --web` serves rerun's web viewer, headless Chromium renders it (WebGL on
SwiftShader, its software rasterizer), and the DevTools protocol captures the page once the
recording has loaded.

    python tools/screenshot_viewer.py [--out docs/figures] [--wait 40]

How:

Needs the viewer extra, tornado (the distributed extra has it) and Chromium (Debian:
apt-get install chromium)."""
from __future__ import annotations

import argparse
import asyncio
import base64
import json
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve(run: Path, port: int) -> tuple[subprocess.Popen, str]:
    """`tturt view RUN --web` and the URL it prints."""
    proc = subprocess.Popen([sys.executable, "-m", "tturt.cli", "view", str(run), "--web", "--web-port", str(port)],
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        found = re.search(r"the web viewer is at (http://\S+)", proc.stderr.readline())
        if found:
            return proc, found.group(1) + "&renderer=webgl"  # WebGPU on SwiftShader crashes (buffer size)
    proc.kill()
    raise SystemExit("tturt view --web did not say where its viewer is")


async def capture(url: str, out: Path, wait: float, size: tuple[int, int]) -> None:
    from tornado.websocket import websocket_connect

    debug = free_port()
    chrome = subprocess.Popen([shutil.which("chromium") or "chromium", "--headless=new", "--no-sandbox",
                               "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                               f"--window-size={size[0]},{size[1]}", f"--remote-debugging-port={debug}", url],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(100):
            try:
                targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{debug}/json"))
                break
            except OSError:
                await asyncio.sleep(0.2)
        page = next(t for t in targets if t["type"] == "page")
        ws = await websocket_connect(page["webSocketDebuggerUrl"], max_message_size=100 * 2**20)
        await asyncio.sleep(wait)  # the wasm viewer loads, connects and draws the recording
        await ws.write_message(json.dumps({"id": 1, "method": "Page.captureScreenshot", "params": {"format": "png"}}))
        while (answer := json.loads(await ws.read_message())).get("id") != 1:
            pass
        out.write_bytes(base64.b64decode(answer["result"]["data"]))
    finally:
        chrome.terminate()
        chrome.wait(10)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "figures",
                    help="the folder of viewer.png and viewer-predictive.png")
    ap.add_argument("--wait", type=float, default=40.0, help="s for the viewer to load before the capture")
    args = ap.parse_args()
    if shutil.which("chromium") is None:
        raise SystemExit("needs Chromium (Debian: apt-get install chromium)")
    for name, policy in (("viewer.png", "paper"), ("viewer-predictive.png", "predictive")):
        with tempfile.TemporaryDirectory() as folder:
            run = Path(folder) / "run"  # the paper's start at 1.5 s tilts, 20 s
            subprocess.run([sys.executable, "-m", "tturt.cli", "simulate", "--tilt-duration", "1.5", "--t-end", "20",
                            "--switching-policy", policy, "--out", str(run), "--plot", "", "--quiet"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
            viewer, url = serve(run, free_port())
            try:
                asyncio.run(capture(url, args.out / name, args.wait, (1600, 900)))
            finally:
                viewer.send_signal(signal.SIGINT)
                viewer.communicate(timeout=20)
        print(f"wrote {args.out / name}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
