"""Speed of the render and SIFT stages per image, against a stored reference run.

Renders ``--images`` images spread over the ``room`` preset (single numba thread, so the number
is per core), times the exposure and PNG encoding, then SIFT on the same images, and prints the
milliseconds per image next to the reference (benchmarks/reference/render_features.json) with
their ratio. ``--save`` stores this run as the new reference.

    .venv/bin/python benchmarks/render_features.py
    .venv/bin/python benchmarks/render_features.py --images 48 --save
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numba
import numpy as np
import yaml

from landmarkdb.camera import Camera
from landmarkdb.render.capture import camera_pose, plan
from landmarkdb.features import detect, sift_detector
from landmarkdb.render.raycast import TexturePyramids, render_image
from landmarkdb.render.room import build_room
from landmarkdb.render.synthesize import expose
from landmarkdb.render.textures import all_textures

from _reference import report

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "benchmarks" / "reference" / "render_features.json"


def run(n_images: int, preset_name: str) -> dict:
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    preset = config["render"]["presets"][preset_name]
    numba.set_num_threads(1)
    cv2.setNumThreads(1)
    t = time.process_time()
    scene = build_room(preset)
    pyramids = TexturePyramids(all_textures(scene))
    setup = time.process_time() - t
    _, cameras = plan(preset)
    cam = preset["camera"]
    camera = Camera.from_hfov(cam["width"], cam["height"], cam["hfov_deg"])
    render_image(scene, pyramids, camera, *camera_pose(cameras, 0), 1)  # JIT warm-up
    detector = sift_detector(config["features"]["sift"])
    rows = np.linspace(0, cameras.num_rows - 1, n_images).round().astype(int)
    times = {"render": 0.0, "expose+png": 0.0, "sift": 0.0}
    keypoints = []
    for i in rows:
        a = time.process_time()
        linear = render_image(scene, pyramids, camera, *camera_pose(cameras, int(i)),
                              preset["supersampling"])
        b = time.process_time()
        img = expose(linear, 1.0, preset["exposure"]["noise_sigma"], int(i))
        ok, png = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY])
        c = time.process_time()
        kp, _ = detect(detector, cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
        d = time.process_time()
        times["render"] += b - a
        times["expose+png"] += c - b
        times["sift"] += d - c
        keypoints.append(len(kp))
    out = {f"{k}_ms_per_image": 1e3 * v / n_images for k, v in times.items()}
    out.update(setup_s=setup, images=n_images, preset=preset_name,
               keypoints_mean=float(np.mean(keypoints)), keypoints_min=int(np.min(keypoints)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=48)
    ap.add_argument("--preset", default="room")
    ap.add_argument("--save", action="store_true", help="store this run as the reference")
    args = ap.parse_args()
    result = run(args.images, args.preset)
    report(result, REFERENCE, args.save)


if __name__ == "__main__":
    main()
