"""The tiled renderer against the reference ray caster: CPU per image and image differences.

Renders ``--images`` cameras spread over a preset's plan with both kernels, interleaved (single
numba thread, so the numbers are per core), and prints the CPU milliseconds per image of each,
the mean and largest absolute grey-level difference of the linear renders, the share of 8-bit
values that differ after the same exposure, and SIFT keypoint repeatability (the share of the
reference's keypoints with a keypoint of the tiled image within 1 px).

    .venv/bin/python benchmarks/render_tiles.py --images 24
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import cv2
import numba
import numpy as np
import yaml
from scipy.spatial import cKDTree

from landmarkdb.camera import Camera
from landmarkdb.features import detect, sift_detector
from landmarkdb.render import raycast
from landmarkdb.render.capture import camera_pose, plan
from landmarkdb.render.room import build_room
from landmarkdb.render.synthesize import expose
from landmarkdb.render.textures import all_textures

ROOT = Path(__file__).resolve().parents[1]


def reference(scene, pyramids, camera, R, t, ss):
    """render_image with the reference kernel (same culling)."""
    R_wc, C = raycast._world_from_cam(R, t)
    lights = np.array([[*li.position, li.intensity] for li in scene.lights], np.float64).reshape(-1, 4)
    rects = scene.rect_array()
    seen = raycast.in_view(rects, camera, R, t)
    return raycast._render_reference(
        R_wc, C, camera.fx, camera.fy, camera.cx, camera.cy, camera.width, camera.height, ss,
        np.ascontiguousarray(rects[seen]), float(scene.texels_per_m), pyramids.buffer,
        np.ascontiguousarray(pyramids.meta[seen]), np.ascontiguousarray(pyramids.n_levels[seen]),
        lights, float(scene.ambient))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--images", type=int, default=24)
    ap.add_argument("--preset", default="room")
    args = ap.parse_args()
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    preset = config["render"]["presets"][args.preset]
    numba.set_num_threads(1)
    cv2.setNumThreads(1)
    scene = build_room(preset)
    pyramids = raycast.TexturePyramids(all_textures(scene))
    _, cameras = plan(preset)
    cam = preset["camera"]
    camera = Camera.from_hfov(cam["width"], cam["height"], cam["hfov_deg"])
    ss = int(preset["supersampling"])
    detector = sift_detector(config["features"]["sift"])
    pose0 = camera_pose(cameras, 0)
    reference(scene, pyramids, camera, *pose0, ss), raycast.render_image(scene, pyramids, camera, *pose0, ss)
    cpu = {"reference": 0.0, "tiled": 0.0}
    mean_abs, max_abs, moved, repeat = [], 0.0, [], []
    for k, i in enumerate(np.linspace(0, cameras.num_rows - 1, args.images).round().astype(int)):
        R, t = camera_pose(cameras, int(i))
        images = {}
        for name in (("reference", "tiled") if k % 2 == 0 else ("tiled", "reference")):
            a = time.process_time()
            if name == "reference":
                images[name] = reference(scene, pyramids, camera, R, t, ss)
            else:
                images[name] = raycast.render_image(scene, pyramids, camera, R, t, ss)
            cpu[name] += time.process_time() - a
        diff = np.abs(images["tiled"] - images["reference"])
        mean_abs.append(float(diff.mean()))
        max_abs = max(max_abs, float(diff.max()))
        exposed = {n: expose(im, 1.0, preset["exposure"]["noise_sigma"], int(i)) for n, im in images.items()}
        moved.append(float(np.mean(exposed["tiled"] != exposed["reference"])))
        kp = {n: detect(detector, cv2.cvtColor(im, cv2.COLOR_BGR2GRAY))[0] for n, im in exposed.items()}
        if len(kp["reference"]) and len(kp["tiled"]):
            near, _ = cKDTree(kp["tiled"][:, :2]).query(kp["reference"][:, :2])
            repeat.append(float(np.mean(near <= 1.0)))
    n = args.images
    print(f"CPU ms per image: reference {1e3 * cpu['reference'] / n:.1f}, tiled "
          f"{1e3 * cpu['tiled'] / n:.1f} (x{cpu['reference'] / cpu['tiled']:.2f})")
    print(f"linear grey-level difference: mean {np.mean(mean_abs):.4f}, max {max_abs:.3f}; "
          f"8-bit values moved by exposure rounding: {100 * np.mean(moved):.2f} %")
    print(f"SIFT keypoint repeatability (1 px): mean {np.mean(repeat):.4f}, min {np.min(repeat):.4f}")


if __name__ == "__main__":
    main()
