"""Render a report page in headless Chromium to PNG screenshots, to check how it really looks.

    .venv/bin/python benchmarks/screenshot_report.py reports/room/index.html shots/room.png
    .venv/bin/python benchmarks/screenshot_report.py reports/room/index.html shots/room.png \
        --height 16000 --tiles 1800

The window is ``--width`` x ``--height`` pixels (a page longer than that is cut off; the blank
space below a shorter page is trimmed). ``--tiles H`` also writes the screenshot cut into pieces
of H pixels (``room_1.png``, ...), small enough to look at one by one. Needs Debian's
``chromium`` (``apt-get install -y chromium``).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars")


def chromium() -> str | None:
    """The Chromium executable on PATH, if any."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


def screenshot(page: Path, out: Path, width: int = 1400, height: int = 4000, timeout: float = 120.0) -> Path:
    """Screenshot of ``page`` in a width x height window, the blank space below the page trimmed."""
    exe = chromium()
    if exe is None:
        raise RuntimeError("chromium is not installed (apt-get install -y chromium)")
    out.parent.mkdir(parents=True, exist_ok=True)
    url = page.resolve().as_uri()
    with tempfile.TemporaryDirectory() as profile:
        run = subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--screenshot={out}",
                              f"--window-size={width},{height}", url],
                             capture_output=True, text=True, timeout=timeout)
    if run.returncode != 0 or not out.is_file():
        raise RuntimeError(f"chromium failed ({run.returncode}): {run.stderr[-2000:]}")
    image = Image.open(out).convert("RGB")
    ink = np.flatnonzero((np.asarray(image.convert("L")) < 250).any(axis=1))
    if len(ink) and ink[-1] + 40 < image.height:
        image.crop((0, 0, image.width, int(ink[-1]) + 40)).save(out)
    return out


def tiles(shot: Path, tile_height: int) -> list[Path]:
    """Cut a screenshot into pieces of ``tile_height`` pixels: <stem>_1.png, <stem>_2.png, ..."""
    image = Image.open(shot)
    paths = []
    for n, top in enumerate(range(0, image.height, tile_height), 1):
        path = shot.with_name(f"{shot.stem}_{n}{shot.suffix}")
        image.crop((0, top, image.width, min(top + tile_height, image.height))).save(path)
        paths.append(path)
    return paths


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("page", type=Path, help="the report's index.html")
    ap.add_argument("out", type=Path, help="the PNG to write")
    ap.add_argument("--width", type=int, default=1400, help="window width (px)")
    ap.add_argument("--height", type=int, default=4000, help="window height (px)")
    ap.add_argument("--tiles", type=int, default=0, metavar="H", help="also cut into pieces of H px")
    args = ap.parse_args(argv)
    shot = screenshot(args.page, args.out, args.width, args.height)
    print(shot)
    for path in tiles(shot, args.tiles) if args.tiles else []:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
