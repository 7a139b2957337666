"""Screenshots of a .rrd recording as the rerun web viewer draws it (headless Chromium).

``rerun rrd verify`` checks that a recording decodes; it cannot tell whether the picture is
right (a mirrored map, a flat plot, a camera framed on nothing). This developer script opens
the recording in the web viewer that ships with rerun-sdk and saves what it shows, with the
recording's own default blueprint, at the end of the recording (where the viewer puts the time
cursor when a file is opened)::

    python3 tools/screenshot_rrd.py runs/map2-target-s0-seed0/run.rrd --out /tmp/run.png
    python3 tools/screenshot_rrd.py RUN.rrd --out docs/screenshots/after_layout.png \\
        --size 1600x1000 --crop 0,0,0.6,1 --crop-out docs/screenshots/after_scene.png

How it works: ``rerun --serve-web --bind 127.0.0.1 RUN.rrd`` on two free ports (HTTP viewer +
gRPC proxy holding the recording), Chromium driven by Selenium opens
``http://127.0.0.1:PORT/?url=rerun+http://127.0.0.1:GRPC/proxy&renderer=webgl``, hides the
blueprint/selection/top panels and collapses the time panel (``window._handle
.override_panel_state``, the web viewer's JS handle), waits until two consecutive frames are
identical (the data has streamed in and the software rasteriser has drawn it), saves a PNG
(palette-quantised with Pillow when available, to keep it small) and stops both processes.

Nothing here downloads a browser or a driver. Install (Debian, as root)::

    apt-get update && apt-get install -y chromium chromium-driver
    python3 -m pip install selenium pillow      # selenium 4.x; pillow is optional

Selenium is told the driver and browser paths (``--chromium``, ``--chromedriver``) and runs
with ``SE_OFFLINE=true``, so Selenium Manager never fetches anything. Chromium runs headless
with software WebGL (SwiftShader): expect 20-60 s per screenshot on a small machine. The
viewer's Google-fonts link and its telemetry ping fail without network; that is harmless.

This script is never imported by the package and never run in CI.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import IO

CHROMIUM_FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
]

# Panel states of the web viewer (``override_panel_state(panel, state)``).
PANELS = {"blueprint": "hidden", "selection": "hidden", "top": "hidden", "time": "collapsed"}


def main(argv: list[str] | None = None) -> int:
    args = _parse(argv)
    rrd = Path(args.rrd).resolve()
    if not rrd.is_file():
        print(f"no such recording: {rrd}", file=sys.stderr)
        return 2
    width, height = (int(v) for v in args.size.lower().split("x"))
    with _serve(rrd, args.rerun) as url, _browser(args, width, height) as driver:
        driver.get(url)
        _wait_for_handle(driver, timeout_s=args.timeout)
        for panel, state in PANELS.items():
            driver.execute_script(
                "window._handle.override_panel_state(arguments[0], arguments[1]);", panel, state
            )
        png = _settled_screenshot(driver, args.min_wait, args.timeout)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _save(png, out, None, args.colors)
    written = [out]
    for crop, crop_out in zip(args.crop or [], args.crop_out or [], strict=False):
        box = tuple(float(v) for v in crop.split(","))
        _save(png, Path(crop_out), box, args.colors)
        written.append(Path(crop_out))
    for path in written:
        print(f"wrote {path} ({path.stat().st_size // 1024} KiB)")
    return 0


def _parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("rrd", help="the recording (.rrd)")
    p.add_argument("--out", required=True, help="PNG of the whole viewer window")
    p.add_argument("--size", default="1600x1000", help="window size WxH, px (default 1600x1000)")
    p.add_argument(
        "--crop",
        action="append",
        help="x0,y0,x1,y1 as fractions of the window; one --crop-out per --crop",
    )
    p.add_argument("--crop-out", action="append", help="PNG for the matching --crop")
    p.add_argument("--min-wait", type=float, default=15.0, help="s before the first frame compare")
    p.add_argument("--timeout", type=float, default=240.0, help="s to wait for a settled frame")
    p.add_argument("--colors", type=int, default=128, help="palette size, 0 = keep RGB")
    p.add_argument("--rerun", default=None, help="rerun CLI (default: the one of rerun-sdk)")
    p.add_argument("--chromium", default="/usr/bin/chromium")
    p.add_argument("--chromedriver", default="/usr/bin/chromedriver")
    args = p.parse_args(argv)
    if len(args.crop or []) != len(args.crop_out or []):
        p.error("give one --crop-out per --crop")
    return args


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _rerun_cli(explicit: str | None) -> list[str]:
    if explicit:
        return [explicit]
    try:  # the binary inside rerun-sdk's wheel, without the pyenv/python shim in between
        import rerun_cli  # type: ignore[import-not-found]

        exe = Path(rerun_cli.__file__).parent / "rerun"
        if exe.is_file():
            return [str(exe)]
    except ImportError:
        pass
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


@contextlib.contextmanager
def _serve(rrd: Path, rerun: str | None) -> Iterator[str]:
    """Run ``rerun --serve-web`` on the recording; yield the viewer URL; stop it."""
    http_port, grpc_port = _free_port(), _free_port()
    cmd = [
        *_rerun_cli(rerun),
        "--serve-web",
        "--bind",
        "127.0.0.1",
        "--web-viewer-port",
        str(http_port),
        "--port",
        str(grpc_port),
        str(rrd),
    ]
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            base = f"http://127.0.0.1:{http_port}"
            _wait_for_http(base, proc, log)
            source = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
            yield f"{base}/?url={source}&renderer=webgl&hide_welcome_screen"
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


def _wait_for_http(base: str, proc: subprocess.Popen[bytes], log: IO[bytes]) -> None:
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            log.seek(0)
            raise SystemExit(f"rerun --serve-web exited:\n{log.read().decode(errors='replace')}")
        try:
            with urllib.request.urlopen(base, timeout=2):
                return
        except OSError:
            time.sleep(0.5)
    raise SystemExit(f"the web viewer did not answer at {base}")


@contextlib.contextmanager
def _browser(args: argparse.Namespace, width: int, height: int) -> Iterator[object]:
    os.environ["SE_OFFLINE"] = "true"  # Selenium Manager must not download anything
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    for exe in (args.chromium, args.chromedriver):
        if not Path(exe).is_file():
            raise SystemExit(f"{exe} not found: apt-get install -y chromium chromium-driver")
    with tempfile.TemporaryDirectory(prefix="rrd-shot-profile-") as profile:
        options = webdriver.ChromeOptions()
        options.binary_location = args.chromium
        for flag in [
            *CHROMIUM_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={width},{height}",
        ]:
            options.add_argument(flag)
        driver = webdriver.Chrome(service=Service(args.chromedriver), options=options)
        try:
            # --window-size sizes the window, not the page: make the viewport exactly W x H.
            driver.execute_cdp_cmd(
                "Emulation.setDeviceMetricsOverride",
                {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
            )
            yield driver
        finally:
            driver.quit()


def _wait_for_handle(driver: object, timeout_s: float) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if driver.execute_script("return !!window._handle;"):  # type: ignore[attr-defined]
            return
        time.sleep(0.5)
    raise SystemExit("the web viewer did not start (no window._handle)")


def _settled_screenshot(driver: object, min_wait_s: float, timeout_s: float) -> bytes:
    """The first frame after ``min_wait_s`` that equals the one taken 3 s before it."""
    time.sleep(min_wait_s)
    deadline = time.monotonic() + timeout_s
    previous = driver.get_screenshot_as_png()  # type: ignore[attr-defined]
    while time.monotonic() < deadline:
        time.sleep(3.0)
        current = driver.get_screenshot_as_png()  # type: ignore[attr-defined]
        if current == previous:
            return current
        previous = current
    print("warning: the picture never settled; saving the last frame", file=sys.stderr)
    return previous


def _save(png: bytes, out: Path, box: tuple[float, ...] | None, colors: int) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        import io

        from PIL import Image
    except ImportError:
        if box is not None:
            raise SystemExit("--crop needs Pillow: python3 -m pip install pillow") from None
        out.write_bytes(png)
        return
    image = Image.open(io.BytesIO(png)).convert("RGB")
    if box is not None:
        w, h = image.size
        image = image.crop(
            (round(box[0] * w), round(box[1] * h), round(box[2] * w), round(box[3] * h))
        )
    if colors:
        image = image.quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    image.save(out, optimize=True)


if __name__ == "__main__":
    raise SystemExit(main())
