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
from ..reader import Column, csv_columns, load_bounded_yaml, member, number, unique_rows
from ..errors import InputError, shown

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


RIG_MAX_BYTES = 64 * 1024  # a rig.yaml is a few lines
RIG_KEYS = ("height_m", "offsets_deg")
MAX_HEIGHT_M = 100.0  # a camera higher above the floor than this is a typo (the unit, a digit)
_FRAME_FIELDS = (Column("frame", int, low=0), *(Column(c, float, optional=True) for c in FRAME_COLUMNS[1:]))
_IMAGE_FIELDS = (Column("image"), Column("frame", int, low=0), Column("camera", int, low=0))


def read_rig(path: Path) -> tuple[float, tuple[float, ...]]:
    """(height_m, offsets_deg) of a rig.yaml: a positive height up to MAX_HEIGHT_M and a non-empty
    list of offsets in -360..360 deg, numbers each (a quoted "90" or .inf is refused), no other key."""
    if not path.is_file():
        raise InputError(path, "file not found")
    rig = load_bounded_yaml(path, RIG_MAX_BYTES)
    if not isinstance(rig, dict) or any(k not in rig for k in RIG_KEYS):
        raise InputError(path, "must be a mapping that gives height_m and offsets_deg")
    unknown = [k for k in rig if k not in RIG_KEYS]
    if unknown:
        raise InputError(path, f"unknown key(s) {', '.join(shown(k) for k in unknown[:5])} (allowed: "
                               f"{', '.join(RIG_KEYS)})")
    height = number(path, "key 'height_m'", rig["height_m"], 0.0, MAX_HEIGHT_M)
    if not height > 0:
        raise InputError(path, f"key 'height_m' must be positive, got {shown(rig['height_m'])}")
    offsets = rig["offsets_deg"]
    if not isinstance(offsets, list) or not offsets:
        raise InputError(path, f"key 'offsets_deg' must be a non-empty list of numbers, got {shown(offsets)}")
    return height, tuple(number(path, f"key 'offsets_deg' item {i}", o, -360.0, 360.0)
                         for i, o in enumerate(offsets))


def read_recording(folder: str | os.PathLike) -> Recording:
    """Read and validate a trajectory folder (frames.csv, images.csv, rig.yaml).

    Every file is read by :mod:`landmarkdb.reader` (UTF-8 with or without BOM, true line numbers
    after blank lines, numbers finite and bounded, integers range-checked, echoed values capped,
    bounded YAML). images.csv names each image once, each (frame, camera) once, only plain file
    names of ``images/`` and every file there, and gives every frame of frames.csv at least one image.
    """
    root = Path(folder)
    height, offsets = read_rig(root / "rig.yaml")

    fpath = root / "frames.csv"
    frames, lines = csv_columns(fpath, _FRAME_FIELDS)
    if not lines:
        raise InputError(fpath, "no frames")
    for n, (line, frame) in enumerate(zip(lines, frames["frame"])):
        if frame != n:
            raise InputError(fpath, f"line {line}: frames must be numbered 0, 1, ... in order, got {frame}")
    truth = np.c_[frames["x"], frames["y"], frames["yaw_deg"]]
    odo = np.c_[frames["odo_dx"], frames["odo_dy"], frames["odo_dyaw_deg"]][1:]
    for k, c in enumerate(("odo_dx", "odo_dy", "odo_dyaw_deg")):
        gaps = np.flatnonzero(np.isnan(odo[:, k]))
        if len(gaps):
            raise InputError(fpath, f"line {lines[gaps[0] + 1]}: column '{c}' is empty (every frame "
                                    "after the first needs its odometry)")
    truth[:, 2], odo[:, 2] = np.radians(truth[:, 2]), np.radians(odo[:, 2])

    ipath = root / "images.csv"
    data, ilines = csv_columns(ipath, _IMAGE_FIELDS)
    if not (root / "images").is_dir():
        raise InputError(root / "images", "images folder not found")
    for n, name, frame, cam in zip(ilines, data["image"], data["frame"], data["camera"]):
        if frame >= len(lines):
            raise InputError(ipath, f"line {n}: frame {frame} is not in {fpath}")
        if cam >= len(offsets):
            raise InputError(ipath, f"line {n}: camera {cam} is not in rig.yaml (offsets_deg has {len(offsets)})")
        if not member(root / "images", name, ipath, f"line {n}: column 'image'").is_file():
            raise InputError(ipath, f"line {n}: image {shown(name)} is not in {root / 'images'}")
    unique_rows(ipath, ilines, data["image"], "image")
    unique_rows(ipath, ilines, zip(data["frame"], data["camera"]), "(frame, camera)")
    extra = sorted({f.name for f in (root / "images").iterdir() if not f.name.startswith(".")} - set(data["image"]))
    if extra:  # its features would be matched to no frame
        raise InputError(root / "images" / extra[0], f"is not listed in {ipath}"
                         + (f" (and {len(extra) - 1} more files)" if len(extra) > 1 else ""))
    shown_frames = set(data["frame"])
    lacking = [f for f in range(len(lines)) if f not in shown_frames]
    if lacking:
        more = f" (and {len(lacking) - 1} more frames)" if len(lacking) > 1 else ""
        raise InputError(fpath, f"line {lines[lacking[0]]}: frame {lacking[0]} has no image in {ipath}{more}")
    images = pa.table(data, schema=pa.schema([("image", pa.string()), ("frame", pa.int32()),
                                             ("camera", pa.int32())]))
    return Recording(truth, odo, images, height, offsets)
