"""The dataset format shared by rendered presets and users' own photographs.

A dataset is a folder ``data/<name>/`` holding ``images/`` (PNG or JPEG), ``poses.csv`` (one row per
image) and ``camera.yaml`` (pinhole intrinsics and image size). Readers validate at the edge and
raise :class:`InputError` naming the file, row and column.
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from .camera import Camera
from .errors import InputError

POSES_COLUMNS = ("image", "pose", "grid_i", "grid_j", "x", "y", "yaw_deg")
_INT_COLUMNS = ("pose", "grid_i", "grid_j")
_FLOAT_COLUMNS = ("x", "y", "yaw_deg")
POSES_SCHEMA = pa.schema(
    [("image", pa.string())]
    + [(c, pa.int32()) for c in _INT_COLUMNS]
    + [(c, pa.float64()) for c in _FLOAT_COLUMNS]
)
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")


def poses_to_csv(table: pa.Table) -> str:
    """CSV text of a poses table (columns in POSES_COLUMNS order; floats with full precision)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(POSES_COLUMNS)
    cols = [table.column(c).to_pylist() for c in POSES_COLUMNS]
    for row in zip(*cols):
        w.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return out.getvalue()


def read_poses(path: str | os.PathLike) -> pa.Table:
    """Read and validate ``poses.csv``; rows keep file order."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file not found")
    with open(p, newline="") as fh:
        reader = csv.DictReader(fh)
        header = reader.fieldnames or []
        missing = [c for c in POSES_COLUMNS if c not in header]
        if missing:
            raise InputError(p, f"missing column(s) {', '.join(missing)} (need {', '.join(POSES_COLUMNS)})")
        rows = list(reader)
    if not rows:
        raise InputError(p, "no rows: the dataset is empty")
    data: dict[str, list] = {c: [] for c in POSES_COLUMNS}
    for n, row in enumerate(rows, start=2):  # line 1 is the header
        name = (row["image"] or "").strip()
        if not name:
            raise InputError(p, f"line {n}: column 'image' is empty")
        data["image"].append(name)
        for c in _INT_COLUMNS:
            try:
                data[c].append(int(row[c]))
            except (TypeError, ValueError):
                raise InputError(p, f"line {n}: column '{c}' must be an integer, got {row[c]!r}") from None
        for c in _FLOAT_COLUMNS:
            try:
                v = float(row[c])
            except (TypeError, ValueError):
                raise InputError(p, f"line {n}: column '{c}' must be a number, got {row[c]!r}") from None
            if not math.isfinite(v):
                raise InputError(p, f"line {n}: column '{c}' is not finite ({row[c]!r})")
            data[c].append(v)
    table = pa.table(data, schema=POSES_SCHEMA)
    _check_consistency(p, table)
    return table


def _check_consistency(p: Path, table: pa.Table) -> None:
    images = table.column("image").to_pylist()
    seen: dict[str, int] = {}
    for n, name in enumerate(images, start=2):
        if name in seen:
            raise InputError(p, f"line {n}: image {name!r} is listed twice (first on line {seen[name]})")
        seen[name] = n
    pose = np.asarray(table.column("pose"))
    cell = np.c_[table.column("grid_i"), table.column("grid_j"), table.column("x"), table.column("y")]
    order = np.argsort(pose, kind="stable")
    first = {}
    for idx in order:
        key = int(pose[idx])
        if key in first:
            if not np.array_equal(cell[first[key]], cell[idx]):
                raise InputError(p, f"line {idx + 2}: pose {key} has other grid indices or position "
                                    f"than on line {first[key] + 2}")
        else:
            first[key] = idx
    cells = {}
    for key, idx in first.items():
        c = (int(cell[idx, 0]), int(cell[idx, 1]))
        if c in cells:
            raise InputError(p, f"poses {cells[c]} and {key} share grid cell {c}")
        cells[c] = key


def unique_poses(table: pa.Table) -> dict[str, np.ndarray]:
    """One entry per pose, sorted by pose id: pose, grid_i, grid_j, x, y."""
    pose = np.asarray(table.column("pose"))
    ids, first = np.unique(pose, return_index=True)
    return {
        "pose": ids,
        **{c: np.asarray(table.column(c))[first] for c in ("grid_i", "grid_j", "x", "y")},
    }


def read_camera(path: str | os.PathLike) -> Camera:
    """Read and validate ``camera.yaml`` (model PINHOLE: width, height, fx, fy, cx, cy)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file not found")
    try:
        doc = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        raise InputError(p, f"not valid YAML ({exc})") from None
    if not isinstance(doc, dict):
        raise InputError(p, "must be a mapping with keys model, width, height, fx, fy, cx, cy")
    model = doc.get("model", "PINHOLE")
    if model != "PINHOLE":
        raise InputError(p, f"key 'model': only PINHOLE is supported, got {model!r}")
    vals = {}
    for key in ("width", "height", "fx", "fy", "cx", "cy"):
        if key not in doc or doc[key] is None:
            raise InputError(p, f"key '{key}' is missing")
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(p, f"key '{key}' must be a number, got {v!r}")
        if key in ("width", "height", "fx", "fy") and v <= 0:
            raise InputError(p, f"key '{key}' must be positive, got {v!r}")
        vals[key] = v
    for key in ("width", "height"):
        if int(vals[key]) != vals[key]:
            raise InputError(p, f"key '{key}' must be an integer, got {vals[key]!r}")
    return Camera(int(vals["width"]), int(vals["height"]), float(vals["fx"]), float(vals["fy"]),
                  float(vals["cx"]), float(vals["cy"]))


def camera_to_yaml(camera: Camera) -> str:
    """camera.yaml text, with a comment on the pixel convention."""
    head = ("# Pinhole intrinsics in pixels. Pixel convention of OpenCV: the centre of the top-left\n"
            "# pixel is (0, 0); COLMAP's convention puts it at (0.5, 0.5).\n")
    return head + yaml.safe_dump(camera.to_dict(), sort_keys=False)


def image_files(images_dir: str | os.PathLike) -> list[str]:
    """Sorted names of the image files (PNG/JPEG) in a dataset's ``images/`` folder."""
    d = Path(images_dir)
    if not d.is_dir():
        raise InputError(d, "images folder not found")
    return sorted(f.name for f in d.iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES)


def check_images(poses: pa.Table, images_dir: str | os.PathLike, poses_path: str | os.PathLike) -> None:
    """Every image listed in poses.csv exists in images/, and images/ holds nothing else."""
    d = Path(images_dir)
    if not d.is_dir():
        raise InputError(d, "images folder not found")
    listed = poses.column("image").to_pylist()
    present = {f.name for f in d.iterdir() if not f.name.startswith(".")}
    for line, name in enumerate(listed, start=2):
        if name not in present:
            raise InputError(poses_path, f"line {line}: image {name!r} is not in {d}")
    extra = sorted(present - set(listed))
    if extra:
        raise InputError(d / extra[0], f"is not listed in {poses_path}"
                         + (f" (and {len(extra) - 1} more files)" if len(extra) > 1 else ""))


def read_gray(path: str | os.PathLike, camera: Camera) -> np.ndarray:
    """An image as 8-bit grey, checked to be decodable and of the camera's size."""
    import cv2  # local: the dataset readers above do not need OpenCV

    p = Path(path)
    data = p.read_bytes()
    if not data:
        raise InputError(p, "is empty (0 bytes)")
    img = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise InputError(p, "cannot be decoded as an image (corrupt, truncated or not PNG/JPEG)")
    if img.shape != (camera.height, camera.width):
        raise InputError(p, f"is {img.shape[1]}x{img.shape[0]} px but camera.yaml says "
                            f"{camera.width}x{camera.height}")
    return img


def pose_rows(pose_ids: np.ndarray, values: np.ndarray, source: str | os.PathLike) -> np.ndarray:
    """Row indices into the sorted ``pose_ids`` of the pose ids ``values`` read from ``source``."""
    values = np.asarray(values)
    index = np.searchsorted(pose_ids, values)
    if len(values) and (index.max() >= len(pose_ids) or (pose_ids[index] != values).any()):
        raise InputError(source, "column 'pose' holds ids that are not in poses.csv")
    return index
