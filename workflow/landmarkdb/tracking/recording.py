"""A recorded trajectory in the dataset format (``data/<ds>/trajectories/<name>/``).

Files (a user's own sequence brings the same, without ``gt/``):

* ``images/`` — every frame's images;
* ``camera.yaml`` — the pinhole intrinsics (as for a dataset);
* ``rig.yaml`` — ``height_m`` (camera height above the floor) and ``offsets_deg`` (each rig
  camera's heading offset from the robot's heading);
* ``images.csv`` — ``image,frame,camera``: which frame and rig camera each image belongs to;
* ``frames.csv`` — ``frame,x,y,yaw_deg,odo_dx,odo_dy,odo_dyaw_deg``: the true robot pose (empty
  when unknown) and the odometry increment from the previous frame in the robot frame (m, deg;
  empty on frame 0);
* ``gt/cameras.parquet`` (rendered only) — every image's true camera, as for a rendered dataset.

A rendered frame's cameras carry the preset's jitter (position, yaw, tilt) around the robot's
pose and its exposure model, like a database image around its nominal pose.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from ..render.capture import cameras_table
from ..dataset import read_text
from ..errors import InputError

FRAME_COLUMNS = ("frame", "x", "y", "yaw_deg", "odo_dx", "odo_dy", "odo_dyaw_deg")
IMAGE_COLUMNS = ("image", "frame", "camera")


@dataclass(frozen=True)
class Recording:
    """A trajectory as the filters see it: per frame truth (NaN if unknown) and odometry."""

    truth: np.ndarray      # (N, 3) x, y, yaw (rad)
    odometry: np.ndarray   # (N - 1, 3): frame i -> i + 1, robot frame (m, rad)
    images: pa.Table       # image, frame, camera
    height_m: float
    offsets_deg: tuple[float, ...]


def image_name(frame: int, camera: int) -> str:
    return f"f{frame:04d}_c{camera}.png"


def render_plan(poses: np.ndarray, offsets_deg: list[float], height_m: float, jitter: dict,
                gain_sigma: float, rng: np.random.Generator) -> tuple[pa.Table, pa.Table]:
    """(images table, true-cameras table) of a rig at every robot pose (x, y, yaw rad)."""
    rows: dict[str, list] = {c: [] for c in IMAGE_COLUMNS}
    views: dict[str, list] = {c: [] for c in ("image", "pose", "centre", "yaw", "pitch", "roll", "gain")}
    for f, (x, y, yaw) in enumerate(poses):
        for c, off in enumerate(offsets_deg):
            name = image_name(f, c)
            centre = np.array([x, y, height_m]) + rng.normal(0.0, jitter["position_m"], 3)
            pitch, roll = rng.normal(0.0, jitter["tilt_deg"], 2)
            views["image"].append(name)
            views["pose"].append(f)
            views["centre"].append(centre)
            views["yaw"].append(math.degrees(yaw) + off + rng.normal(0.0, jitter["yaw_deg"]))
            views["pitch"].append(pitch)
            views["roll"].append(roll)
            views["gain"].append(float(np.clip(1.0 + rng.normal(0.0, gain_sigma), 0.5, 1.5)))
            for k, v in zip(IMAGE_COLUMNS, (name, f, c)):
                rows[k].append(v)
    images = pa.table(rows, schema=pa.schema([("image", pa.string()), ("frame", pa.int32()),
                                             ("camera", pa.int32())]))
    return images, cameras_table(**views)


def frames_csv(truth: np.ndarray, odometry: np.ndarray) -> str:
    """frames.csv text: the true poses and the odometry into each frame."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(FRAME_COLUMNS)
    for f, (x, y, yaw) in enumerate(truth):
        odo = ["", "", ""] if f == 0 else [repr(float(odometry[f - 1, 0])), repr(float(odometry[f - 1, 1])),
                                           repr(math.degrees(odometry[f - 1, 2]))]
        w.writerow([f, repr(float(x)), repr(float(y)), repr(math.degrees(yaw)), *odo])
    return out.getvalue()


def images_csv(images: pa.Table) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(IMAGE_COLUMNS)
    w.writerows(zip(*(images.column(c).to_pylist() for c in IMAGE_COLUMNS)))
    return out.getvalue()


def rig_yaml(height_m: float, offsets_deg: list[float]) -> str:
    return ("# Camera rig of the trajectory: camera height above the floor (m) and each camera's\n"
            "# heading offset from the robot's heading (deg, counter-clockwise).\n"
            + yaml.safe_dump({"height_m": float(height_m), "offsets_deg": [float(o) for o in offsets_deg]},
                             sort_keys=False))


def _number(path: Path, line: int, key: str, text: str, optional: bool) -> float:
    if optional and (text is None or text.strip() == ""):
        return math.nan
    try:
        v = float(text)
    except (TypeError, ValueError):
        raise InputError(path, f"line {line}: column '{key}' must be a number, got {text!r}") from None
    if not math.isfinite(v):
        raise InputError(path, f"line {line}: column '{key}' is not finite ({text!r})")
    return v


def read_recording(folder: str | os.PathLike) -> Recording:
    """Read and validate a trajectory folder (frames.csv, images.csv, rig.yaml)."""
    root = Path(folder)
    rig_path = root / "rig.yaml"
    if not rig_path.is_file():
        raise InputError(rig_path, "file not found")
    rig = yaml.safe_load(rig_path.read_text()) or {}
    if not isinstance(rig, dict) or "height_m" not in rig or "offsets_deg" not in rig:
        raise InputError(rig_path, "must give height_m and offsets_deg")
    try:
        height, offsets = float(rig["height_m"]), tuple(float(o) for o in rig["offsets_deg"])
    except (TypeError, ValueError):
        raise InputError(rig_path, "height_m must be a number and offsets_deg a list of numbers") from None
    if not offsets:
        raise InputError(rig_path, "offsets_deg is empty")

    fpath = root / "frames.csv"
    if not fpath.is_file():
        raise InputError(fpath, "file not found")
    with io.StringIO(read_text(fpath), newline="") as fh:  # UTF-8 with or without BOM, else a message
        reader = csv.DictReader(fh)
        missing = [c for c in FRAME_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(fpath, f"missing column(s) {', '.join(missing)}")
        rows = list(reader)
    if not rows:
        raise InputError(fpath, "no frames")
    truth = np.full((len(rows), 3), np.nan)
    odo = np.zeros((len(rows) - 1, 3))
    for n, row in enumerate(rows):
        line = n + 2
        if row["frame"] != str(n):
            raise InputError(fpath, f"line {line}: frames must be numbered 0, 1, ... in order, got {row['frame']!r}")
        truth[n] = [_number(fpath, line, k, row[k], True) for k in ("x", "y", "yaw_deg")]
        if n:
            odo[n - 1] = [_number(fpath, line, k, row[k], False) for k in ("odo_dx", "odo_dy", "odo_dyaw_deg")]
    truth[:, 2], odo[:, 2] = np.radians(truth[:, 2]), np.radians(odo[:, 2])

    ipath = root / "images.csv"
    if not ipath.is_file():
        raise InputError(ipath, "file not found")
    with io.StringIO(read_text(ipath), newline="") as fh:  # UTF-8 with or without BOM, else a message
        reader = csv.DictReader(fh)
        missing = [c for c in IMAGE_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise InputError(ipath, f"missing column(s) {', '.join(missing)}")
        irows = list(reader)
    data: dict[str, list] = {c: [] for c in IMAGE_COLUMNS}
    for n, row in enumerate(irows, start=2):
        try:
            frame, cam = int(row["frame"]), int(row["camera"])
        except (TypeError, ValueError):
            raise InputError(ipath, f"line {n}: columns 'frame' and 'camera' must be integers") from None
        if not 0 <= frame < len(rows):
            raise InputError(ipath, f"line {n}: frame {frame} is not in frames.csv")
        if not 0 <= cam < len(offsets):
            raise InputError(ipath, f"line {n}: camera {cam} is not in rig.yaml (offsets_deg has {len(offsets)})")
        if not (root / "images" / row["image"]).is_file():
            raise InputError(ipath, f"line {n}: image {row['image']!r} is not in {root / 'images'}")
        data["image"].append(row["image"])
        data["frame"].append(frame)
        data["camera"].append(cam)
    images = pa.table(data, schema=pa.schema([("image", pa.string()), ("frame", pa.int32()),
                                             ("camera", pa.int32())]))
    return Recording(truth, odo, images, height, offsets)
