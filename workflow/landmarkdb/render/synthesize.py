"""Write a rendered preset in the dataset format, with its ground truth (the render stage's I/O)."""

from __future__ import annotations

import os
import shutil
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numba
import numpy as np
import pyarrow as pa

from ..artifacts import umask_mode, write_parquet, write_text
from ..camera import Camera
from .capture import camera_pose, plan
from ..dataset import camera_to_yaml, poses_to_csv
from ..logs import log, progress
from .raycast import TexturePyramids, render_image
from .room import build_room
from .scene import Scene
from .textures import all_textures

# Huffman-only deflate: as small as the default for noisy renders, and ~1.5x faster to encode
_PNG_FAST = [cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY]


_NOISE_TABLE = np.random.default_rng(20090101).standard_normal(1 << 20).astype(np.float32)


@numba.njit(cache=True, parallel=True)
def _expose(linear, gain, sigma, key, table):
    """uint8 image: linear * gain + sigma * N(0, 1), the noise drawn from ``table`` at an index
    hashed (splitmix64) from ``key`` and the pixel's position, so that it is seeded and does not
    depend on the threading."""
    h, w, c = linear.shape
    out = np.empty((h, w, c), np.uint8)
    mask = np.uint64(table.shape[0] - 1)
    for r in numba.prange(h):
        for x in range(w):
            z = np.uint64(key) + np.uint64(r * w + x + 1) * np.uint64(0x9E3779B97F4A7C15)
            z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
            z = z ^ (z >> np.uint64(31))
            for ch in range(c):  # consecutive table entries for the channels of one pixel
                v = linear[r, x, ch] * gain + sigma * table[(z + np.uint64(ch)) & mask]
                out[r, x, ch] = 0 if v < 0.0 else (255 if v > 255.0 else np.uint8(round(v)))
    return out


def expose(linear: np.ndarray, gain: float, noise_sigma: float, key: int) -> np.ndarray:
    """8-bit image from a linear render: exposure gain, Gaussian sensor noise, rounding.

    ``key`` seeds the noise (the render stage uses a hash of the preset seed and image index).
    """
    return _expose(np.ascontiguousarray(linear, np.float32), np.float32(gain), np.float32(noise_sigma),
                   np.uint64(key), _NOISE_TABLE)


def noise_key(seed: int, image_index: int, stream: int = 2) -> int:
    """The 64-bit noise key of one image: the render stage's images use stream 2 of the preset
    seed; other image sets (queries, trajectories) pass their own seed or stream."""
    return int(np.random.default_rng([seed, stream, image_index]).integers(0, 2**63))


def synthesize_dataset(preset: dict, images_dir: str, poses_csv: str, camera_yaml: str,
                       scene_json: str, cameras_parquet: str, threads: int = 1) -> None:
    """Render every image of ``preset`` and write images/, poses.csv, camera.yaml and gt/."""
    poses, cameras = plan(preset)
    scene = build_room(preset)
    write_text(scene_json, scene.to_json())
    render_views(preset, poses, cameras, images_dir, poses_csv, camera_yaml, cameras_parquet,
                 noise_seed=(int(preset["seed"]), 2), params=preset, inputs={"scene": scene_json},
                 threads=threads, scene=scene)


def render_views(preset: dict, poses: pa.Table, cameras: pa.Table, images_dir: str, poses_csv: str,
                 camera_yaml: str, cameras_parquet: str, noise_seed: tuple[int, int],
                 params: dict, inputs: dict | None = None, threads: int = 1,
                 scene: Scene | None = None) -> None:
    """Render any list of true cameras (a :func:`capture.cameras_table`) in ``preset``'s room with
    its camera, exposure noise and supersampling, and write them in the dataset format: images/
    (replaced atomically), poses.csv (``poses``, one row per image), camera.yaml and the true
    cameras (``cameras_parquet``, with provenance ``params`` and ``inputs``). Image i's noise is
    keyed by :func:`noise_key` of ``noise_seed`` = (seed, stream) and i."""
    numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    scene = scene if scene is not None else build_room(preset)
    textures = all_textures(scene)
    pyramids = TexturePyramids(textures)
    log.info("scene: %d surfaces, %d elements, textures %.0f MB", len(scene.surfaces),
             len(scene.elements), pyramids.buffer.nbytes / 1e6)
    cam_cfg = preset["camera"]
    camera = Camera.from_hfov(int(cam_cfg["width"]), int(cam_cfg["height"]), float(cam_cfg["hfov_deg"]))
    seed, stream = (int(v) for v in noise_seed)
    noise = float(preset["exposure"]["noise_sigma"])
    ss = int(preset["supersampling"])

    final = Path(images_dir)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".images.", dir=final.parent))
    try:
        names = cameras.column("image").to_pylist()
        gains = cameras.column("gain").to_pylist()
        with ThreadPoolExecutor(max_workers=2) as pool:  # PNG encoding overlaps rendering
            pending = []
            for i in progress(range(len(names)), len(names), "render"):
                R, t = camera_pose(cameras, i)
                linear = render_image(scene, pyramids, camera, R, t, ss)
                img = expose(linear, gains[i], noise, noise_key(seed, i, stream))
                pending.append(pool.submit(cv2.imwrite, str(tmp / names[i]), img, _PNG_FAST))
            if not all(f.result() for f in pending):
                raise OSError(f"could not write images into {tmp}")
        os.chmod(tmp, umask_mode(0o777))  # mkdtemp's 0700 would hide the images from other users
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    write_text(poses_csv, poses_to_csv(poses))
    write_text(camera_yaml, camera_to_yaml(camera))
    write_parquet(cameras, cameras_parquet, stage="render", params=params, inputs=inputs or {})
    log.info("rendered %d images of %d poses", len(names), len(set(poses.column("pose").to_pylist())))
