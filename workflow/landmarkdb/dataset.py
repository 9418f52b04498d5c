"""The dataset format shared by rendered presets and users' own photographs.

A dataset is a folder ``data/<name>/`` holding ``images/`` (PNG or JPEG), ``poses.csv`` (one row per
image) and ``camera.yaml`` (pinhole intrinsics and image size). Readers validate at the edge and
raise :class:`InputError` naming the file, row and column.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from .camera import Camera
from .errors import InputError, shown
from .pose_graph import PositionGraph, pose_adjacency, snap_to_grid
from .reader import (MAX_MAGNITUDE, Column, csv_columns, csv_rows, load_bounded_yaml, member, parse_columns,  # noqa: F401
                     read_text, unique_rows)  # (Column, csv_columns, read_text: re-exported for callers)

POSES_COLUMNS = ("image", "pose", "grid_i", "grid_j", "x", "y", "yaw_deg")
GRID_COLUMNS = ("grid_i", "grid_j")  # optional in poses.csv: else snapped from x, y
_INT_COLUMNS = ("pose", "grid_i", "grid_j")
_FLOAT_COLUMNS = ("x", "y", "yaw_deg")
POSES_CSV_SCHEMA = pa.schema(
    [("image", pa.string())]
    + [(c, pa.int32()) for c in _INT_COLUMNS]
    + [(c, pa.float64()) for c in _FLOAT_COLUMNS]
)
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg")
CAMERA_KEYS = ("model", "width", "height", "fx", "fy", "cx", "cy")
MAX_IMAGE_SIDE = 100_000  # px: camera.yaml's width and height
MAX_CAMERA_BYTES = 64 * 1024  # a camera.yaml is a few lines; anything larger is not one
_LINES_KEY = b"landmarkdb.lines"  # poses table metadata: the poses.csv line of every row


def poses_to_csv(table: pa.Table) -> str:
    """CSV text of a poses table (columns in POSES_COLUMNS order; floats with full precision)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(POSES_COLUMNS)
    cols = [table.column(c).to_pylist() for c in POSES_COLUMNS]
    for row in zip(*cols):
        w.writerow([repr(v) if isinstance(v, float) else v for v in row])
    return out.getvalue()


def line_numbers(table: pa.Table) -> list[int]:
    """The poses.csv line of every row of a table read by :func:`read_poses` (else row + 2)."""
    meta = table.schema.metadata or {}
    if _LINES_KEY in meta:
        return json.loads(meta[_LINES_KEY])
    return list(range(2, table.num_rows + 2))


def read_poses(path: str | os.PathLike, snap_spacing: float | None = None) -> pa.Table:
    """Read and validate ``poses.csv`` (UTF-8, with or without BOM); rows keep file order.

    Grid indices are optional: without columns grid_i, grid_j (or with both empty in every row)
    each pose's x, y is snapped to a grid of ``snap_spacing`` metres whose origin is the minimum
    x, y (:func:`pose_graph.snap_to_grid`). Two poses snapping to one cell are an InputError.
    Messages give the line in the file (:func:`line_numbers`).
    Without grid indices and with ``snap_spacing`` None, grid_i and grid_j stay null: the pose
    graph is then built from the positions (:func:`pose_graph.position_adjacency`).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file not found")
    header, rows, lines = csv_rows(p)
    missing = [c for c in POSES_COLUMNS if c not in header and c not in GRID_COLUMNS]
    if missing:
        raise InputError(p, f"missing column(s) {', '.join(missing)} (need {', '.join(POSES_COLUMNS)}; "
                            f"{' and '.join(GRID_COLUMNS)} may be left out)")
    if not rows:
        raise InputError(p, "no rows: the dataset is empty")
    snapped = not _grid_given(p, header, rows)
    types = {"image": str, "pose": int, "grid_i": int, "grid_j": int, "x": float, "y": float, "yaw_deg": float}
    parsed = parse_columns(p, rows, lines, [Column(c, types[c]) for c in POSES_COLUMNS
                                            if not (snapped and c in GRID_COLUMNS)])
    data = {c: parsed.get(c, []) for c in POSES_COLUMNS}
    if snapped and snap_spacing is None:
        data["grid_i"] = data["grid_j"] = [None] * len(rows)
    elif snapped:
        pose = np.asarray(data["pose"])
        _, first, index = np.unique(pose, return_index=True, return_inverse=True)
        cells = snap_to_grid(np.c_[data["x"], data["y"]][first], snap_spacing)[index]
        data["grid_i"], data["grid_j"] = cells[:, 0].tolist(), cells[:, 1].tolist()
    schema = POSES_CSV_SCHEMA.with_metadata({_LINES_KEY: json.dumps(lines).encode()})
    table = pa.table(data, schema=schema)
    _check_consistency(p, table, snap_spacing if snapped else None)
    return table


def has_grid(table: pa.Table) -> bool:
    """The poses table has grid indices (given or snapped), so its pose graph can be the grid."""
    return table.column("grid_i").null_count == 0


def _grid_given(p: Path, header: list[str], rows: list[dict]) -> bool:
    """poses.csv gives grid indices: both columns, not empty in every row (else they are snapped)."""
    given = [c for c in GRID_COLUMNS if c in header]
    if len(given) == 1:
        other = next(c for c in GRID_COLUMNS if c not in given)
        raise InputError(p, f"missing column {other} beside {given[0]}: give both grid indices, or "
                            "neither to snap x, y to a grid")
    return bool(given) and any((row[c] or "").strip() for row in rows for c in GRID_COLUMNS)


def has_grid_indices(path: str | os.PathLike) -> bool:
    """``poses.csv`` gives grid indices (so pose_graph.snap_spacing does not apply to it)."""
    p = Path(path)
    try:
        header, rows, _ = csv_rows(p)
        return _grid_given(p, header, rows)
    except (InputError, OSError):
        return True  # a bad file: the dataset checks of the features stage name the problem


def _check_consistency(p: Path, table: pa.Table, snap_spacing: float | None = None) -> None:
    images = table.column("image").to_pylist()
    lines = line_numbers(table)
    for n, name in zip(lines, images):
        member("images", name, p, f"line {n}: column 'image'")
    unique_rows(p, lines, images, "image")
    pose = np.asarray(table.column("pose"))
    if not has_grid(table):  # positions only: check one position per pose (each its own cell)
        table = table.set_column(2, "grid_i", pa.array(np.zeros(len(pose)), pa.int32())) \
                     .set_column(3, "grid_j", pa.array(pose, pa.int32()))
    cell = np.c_[table.column("grid_i"), table.column("grid_j"), table.column("x"), table.column("y")]
    order = np.argsort(pose, kind="stable")
    first = {}
    for idx in order:
        key = int(pose[idx])
        if key in first:
            if not np.array_equal(cell[first[key]], cell[idx]):
                raise InputError(p, f"line {lines[idx]}: pose {key} has other grid indices or position "
                                    f"than on line {lines[first[key]]}")
        else:
            first[key] = idx
    cells = {}
    for key, idx in first.items():
        c = (int(cell[idx, 0]), int(cell[idx, 1]))
        if c in cells and snap_spacing is not None:
            (xa, ya), (xb, yb) = cell[first[cells[c]], 2:], cell[idx, 2:]
            raise InputError(p, f"poses {cells[c]} at ({xa:g}, {ya:g}) and {key} at ({xb:g}, {yb:g}) "
                                f"snap to one grid cell {c} at pose_graph.snap_spacing {snap_spacing:g} m: "
                                f"give grid_i, grid_j or a smaller spacing")
        if c in cells:
            raise InputError(p, f"poses {cells[c]} and {key} share grid cell {c}")
        cells[c] = key


def check_pose_graph(poses: pa.Table, connectivity: int, source: str | os.PathLike,
                     graph: PositionGraph | None = None) -> None:
    """Every pose has a neighbour in the pose graph (unless it is the only pose): the grid of
    ``connectivity``, or the position graph ``graph``.

    An isolated pose can never share a region with another pose, and in practice it is a typo in
    grid_i/grid_j; a single-pose dataset is valid.
    """
    if graph is None and not has_grid(poses):
        raise InputError(source, "no grid indices (columns grid_i, grid_j) but pose_graph.graph is "
                                 "grid: give them, set pose_graph.snap_spacing to snap x, y to a grid, "
                                 "or set pose_graph.graph to auto to join the poses by position")
    up = unique_poses(poses)
    if len(up["pose"]) < 2:
        return
    xy = np.c_[up["x"], up["y"]]
    degree = pose_adjacency(up["grid_i"], up["grid_j"], xy, connectivity, graph).sum(axis=1)
    alone = np.flatnonzero(degree == 0)
    if len(alone):
        k = int(alone[0])
        line = line_numbers(poses)[int(np.flatnonzero(np.asarray(poses.column("pose")) == up["pose"][k])[0])]
        more = f" (and {len(alone) - 1} more such poses)" if len(alone) > 1 else ""
        if graph is not None:
            raise InputError(source, f"line {line}: pose {up['pose'][k]} at ({xy[k, 0]:g}, {xy[k, 1]:g}) "
                                     f"has no neighbour in the {graph.kind} pose graph{more}: raise "
                                     f"pose_graph.{_GRAPH_SETTING[graph.kind]} (now "
                                     f"{getattr(graph, _GRAPH_SETTING[graph.kind])}) or set "
                                     "pose_graph.graph to rng (always connected)")
        raise InputError(source, f"line {line}: pose {up['pose'][k]} at grid cell "
                                 f"({up['grid_i'][k]}, {up['grid_j'][k]}) has no neighbour in the "
                                 f"{connectivity}-connected pose graph{more}; check its grid_i, grid_j "
                                 "(or x, y where they are snapped to the grid, at pose_graph.snap_spacing), "
                                 "or leave the grid indices out and pose_graph.snap_spacing null to join "
                                 "the poses by position (pose_graph.graph auto)")


_GRAPH_SETTING = {"knn": "k", "radius": "radius"}  # position graph -> its size setting


def unique_poses(table: pa.Table) -> dict[str, np.ndarray]:
    """One entry per pose, sorted by pose id: pose, grid_i, grid_j, x, y (grid_i and grid_j are
    None for a table without grid indices, see :func:`has_grid`)."""
    pose = np.asarray(table.column("pose"))
    ids, first = np.unique(pose, return_index=True)
    grid = has_grid(table)
    return {
        "pose": ids,
        **{c: np.asarray(table.column(c))[first] if grid else None for c in GRID_COLUMNS},
        **{c: np.asarray(table.column(c))[first] for c in ("x", "y")},
    }


def image_pose_index(table: pa.Table) -> np.ndarray:
    """Each row's (image's) pose as an index into the sorted pose ids of :func:`unique_poses`: the
    one image -> pose index of every stage."""
    return np.unique(np.asarray(table.column("pose")), return_inverse=True)[1]


def read_camera(path: str | os.PathLike) -> Camera:
    """Read and validate ``camera.yaml`` (model PINHOLE: width, height, fx, fy, cx, cy; no other
    key, each once; the principal point inside the image)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file not found")
    doc = load_bounded_yaml(p, MAX_CAMERA_BYTES)
    if not isinstance(doc, dict):
        raise InputError(p, "must be a mapping with keys model, width, height, fx, fy, cx, cy")
    unknown = [k for k in doc if k not in CAMERA_KEYS]
    if unknown:
        raise InputError(p, f"unknown key(s) {', '.join(shown(k) for k in unknown[:5])} "
                            f"(allowed: {', '.join(CAMERA_KEYS)})")
    model = doc.get("model", "PINHOLE")
    if model != "PINHOLE":
        raise InputError(p, f"key 'model': only PINHOLE is supported, got {shown(model)}")
    vals = {}
    for key in CAMERA_KEYS[1:]:
        if key not in doc or doc[key] is None:
            raise InputError(p, f"key '{key}' is missing")
        v = doc[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(p, f"key '{key}' must be a number, got {shown(v)}")
        if not math.isfinite(v):
            raise InputError(p, f"key '{key}' must be finite, got {shown(v)}")
        if key in ("width", "height", "fx", "fy") and v <= 0:
            raise InputError(p, f"key '{key}' must be positive, got {shown(v)}")
        if key in ("fx", "fy") and v > MAX_MAGNITUDE:
            raise InputError(p, f"key '{key}' = {shown(v)} is out of range (at most {MAX_MAGNITUDE:g} px)")
        vals[key] = v
    for key in ("width", "height"):
        if int(vals[key]) != vals[key] or vals[key] > MAX_IMAGE_SIDE:
            raise InputError(p, f"key '{key}' must be an integer up to {MAX_IMAGE_SIDE} px, got "
                                f"{shown(vals[key])}")
    for key, side in (("cx", "width"), ("cy", "height")):
        if not -0.5 <= vals[key] <= vals[side] - 0.5:
            raise InputError(p, f"key '{key}' must lie inside the image (-0.5 .. {side} - 0.5 = "
                                f"{vals[side] - 0.5:g} px), got {shown(vals[key])}")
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
    for line, name in zip(line_numbers(poses), listed):
        if name not in present:
            raise InputError(poses_path, f"line {line}: image {shown(name)} is not in {d}")
        if not (d / name).exists():
            raise InputError(d / name, f"is a link to {shown(os.readlink(d / name), 200)}, which does "
                                       "not exist")
    extra = sorted(present - set(listed))
    if extra:
        raise InputError(d / extra[0], f"is not listed in {poses_path}"
                         + (f" (and {len(extra) - 1} more files)" if len(extra) > 1 else ""))


def probe_image(path: str | os.PathLike, camera: Camera, verify: bool = True) -> None:
    """Check an image file without decoding it: a PNG/JPEG of the camera's size, and with
    ``verify`` also complete.

    The header gives type and size (~0.1 ms); ``verify`` reads the whole file (~1 ms per 640x480
    PNG): a PNG's chunk checksums reveal a cut or damaged file, a JPEG without its end-of-image
    marker is cut. Damage inside JPEG data is found by :func:`read_gray`, or not at all (libjpeg
    decodes what it can).
    """
    from PIL import Image  # local: only the image checks need Pillow

    p = Path(path)
    if p.stat().st_size == 0:
        raise InputError(p, "is empty (0 bytes)")
    limit, Image.MAX_IMAGE_PIXELS = Image.MAX_IMAGE_PIXELS, None  # opening reads the header only:
    try:  # the size is checked against camera.yaml (bounded) before anything is decoded
        img = Image.open(p, formats=("PNG", "JPEG"))
    except (OSError, ValueError):
        raise InputError(p, "is not a PNG or JPEG image (unreadable header)") from None
    finally:
        Image.MAX_IMAGE_PIXELS = limit
    with img:
        if img.size != (camera.width, camera.height):
            raise InputError(p, f"is {img.width}x{img.height} px but camera.yaml says "
                                f"{camera.width}x{camera.height}")
        if not verify:
            return
        if img.format == "PNG":
            try:
                img.verify()
            except (OSError, SyntaxError, EOFError) as exc:
                raise InputError(p, f"is truncated or corrupt (PNG check: {exc})") from None
        elif b"\xff\xd9" not in p.read_bytes():
            raise InputError(p, "is truncated (no JPEG end-of-image marker)")


def check_grid_positions(poses: pa.Table, max_offset: float, source: str | os.PathLike) -> None:
    """Every pose's x, y lies within ``max_offset`` grid spacings of its cell's nominal position.

    The nominal positions are an affine grid ``o + A (grid_i, grid_j)`` (any origin, spacing and
    orientation) fitted to the poses in least squares, dropping the worst pose while one is off
    by more than the bound (so that one wrong pose cannot bend the grid towards it). A pose far
    from its cell contradicts the grid that the pose graph and the regions use, while its x, y
    feed the classes' geometry check and the pose fit. Only for grid indices given in poses.csv
    (snapped ones lie within half a spacing by construction); fewer than 3 poses are not checked.
    """
    up = unique_poses(poses)
    n = len(up["pose"])
    if n < 3:
        return
    ij = np.c_[up["grid_i"], up["grid_j"], np.ones(n)].astype(np.float64)
    xy = np.c_[up["x"], up["y"]]
    keep = np.ones(n, dtype=bool)
    while True:
        coef = np.linalg.lstsq(ij[keep], xy[keep], rcond=None)[0]  # rows: step along i, along j, origin
        steps = [s for s, varies in zip(np.linalg.norm(coef[:2], axis=1), np.ptp(ij[keep, :2], axis=0))
                 if varies]
        spacing = min(steps) if steps else 0.0
        if not spacing > 1e-9:
            raise InputError(source, "the poses' x, y do not change with grid_i, grid_j: give each "
                                     "pose its position (m), or leave the grid indices out")
        offset = np.linalg.norm(ij @ coef - xy, axis=1)
        worst = int(np.argmax(np.where(keep, offset, -1.0)))
        if offset[worst] <= max_offset * spacing or keep.sum() <= 3:
            break
        keep[worst] = False
    bad = np.flatnonzero(offset > max_offset * spacing)
    if len(bad):
        k = int(bad[np.argmax(offset[bad])])
        nominal = ij[k] @ coef
        line = line_numbers(poses)[int(np.flatnonzero(np.asarray(poses.column("pose")) == up["pose"][k])[0])]
        more = f" (and {len(bad) - 1} more such poses)" if len(bad) > 1 else ""
        raise InputError(source, f"line {line}: pose {up['pose'][k]} at ({up['x'][k]:g}, {up['y'][k]:g}) "
                                 f"is {offset[k]:.3g} m from the nominal position ({nominal[0]:.3g}, "
                                 f"{nominal[1]:.3g}) of its grid cell ({up['grid_i'][k]}, "
                                 f"{up['grid_j'][k]}), more than pose_graph.max_grid_offset = "
                                 f"{max_offset:g} x the {spacing:.3g} m grid spacing{more}; check its "
                                 "grid_i, grid_j and x, y")


def read_dataset(poses_path: str | os.PathLike, camera_path: str | os.PathLike,
                 images_dir: str | os.PathLike, connectivity: int,
                 snap_spacing: float | None = None, graph: PositionGraph | None = None,
                 max_grid_offset: float | None = None) -> tuple[pa.Table, Camera]:
    """Read and validate a whole dataset before any work: poses.csv, camera.yaml, the pose graph,
    positions against given grid indices (:func:`check_grid_positions`, unless
    ``max_grid_offset`` is None), the images/ folder against poses.csv, and every image's header
    (:func:`probe_image` without ``verify``: type and size). ``snap_spacing``: as for
    :func:`read_poses`; ``graph``: as for :func:`check_pose_graph`."""
    poses = read_poses(poses_path, snap_spacing)
    camera = read_camera(camera_path)
    check_pose_graph(poses, connectivity, poses_path, graph)
    if max_grid_offset is not None and has_grid_indices(poses_path):
        check_grid_positions(poses, max_grid_offset, poses_path)
    check_images(poses, images_dir, poses_path)
    for name in poses.column("image").to_pylist():
        probe_image(Path(images_dir) / name, camera, verify=False)
    return poses, camera


def configured_position_graph(poses_path: str | os.PathLike, pose_graph: dict) -> PositionGraph | None:
    """The position graph the ``pose_graph`` config section gives the dataset of ``poses_path``,
    or None where its pose graph is the grid (grid indices in poses.csv, or snap_spacing set)."""
    from .pose_graph import position_graph_settings

    gridded = ((Path(poses_path).is_file() and has_grid_indices(poses_path))
               or pose_graph["snap_spacing"] is not None)
    position = position_graph_settings(pose_graph, gridded)
    return PositionGraph(**position) if position else None


def read_configured_dataset(poses_path: str | os.PathLike, camera_path: str | os.PathLike,
                            images_dir: str | os.PathLike, pose_graph: dict) -> tuple[pa.Table, Camera]:
    """:func:`read_dataset` with the checks of the ``pose_graph`` config section (connectivity,
    snap spacing, the position graph of a dataset without a grid, grid offset bound)."""
    return read_dataset(poses_path, camera_path, images_dir, int(pose_graph["connectivity"]),
                        pose_graph["snap_spacing"], configured_position_graph(poses_path, pose_graph),
                        pose_graph.get("max_grid_offset"))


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
