"""SIFT keypoints and descriptors (OpenCV) as Arrow tables.

Descriptors are Lowe's 8-bit SIFT vectors (norm ~512). Keypoints are put in a canonical order
(y, x, size, angle, response, octave), so the output does not depend on OpenCV's threading.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import pyarrow as pa

from .camera import Camera
from .dataset import probe_image, read_gray
from .logs import progress

DESCRIPTOR_SIZE = 128
FEATURES_SCHEMA = pa.schema([
    ("image", pa.string()),
    ("keypoint", pa.int32()),
    ("x", pa.float32()),
    ("y", pa.float32()),
    ("size", pa.float32()),
    ("angle", pa.float32()),
    ("response", pa.float32()),
    ("octave", pa.int32()),
    ("descriptor", pa.list_(pa.uint8(), DESCRIPTOR_SIZE)),
])


def sift_detector(params: dict) -> cv2.SIFT:
    """An OpenCV SIFT detector from the ``features.sift`` config section."""
    return cv2.SIFT_create(
        nfeatures=int(params["nfeatures"]),
        nOctaveLayers=int(params["n_octave_layers"]),
        contrastThreshold=float(params["contrast_threshold"]),
        edgeThreshold=float(params["edge_threshold"]),
        sigma=float(params["sigma"]),
        descriptorType=cv2.CV_8U,
    )


def detect(detector: cv2.SIFT, gray: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Keypoints (N, 6: x, y, size, angle, response, octave) and uint8 descriptors (N, 128)."""
    kps, desc = detector.detectAndCompute(gray, None)
    if not kps:
        return np.zeros((0, 6), np.float64), np.zeros((0, DESCRIPTOR_SIZE), np.uint8)
    kp = np.array([(k.pt[0], k.pt[1], k.size, k.angle, k.response, k.octave) for k in kps])
    order = np.lexsort(kp[:, [5, 4, 3, 2, 0, 1]].T)  # primary key y, then x, size, ...
    return kp[order], np.ascontiguousarray(desc[order], dtype=np.uint8)


def features_table(image: str, keypoints: np.ndarray, descriptors: np.ndarray) -> pa.Table:
    """One image's features in the features.parquet schema."""
    n = len(keypoints)
    flat = pa.array(descriptors.reshape(-1), type=pa.uint8())
    return pa.table({
        "image": pa.array([image] * n, pa.string()),
        "keypoint": pa.array(np.arange(n, dtype=np.int32)),
        **{name: pa.array(keypoints[:, i].astype(np.float32))
           for i, name in enumerate(("x", "y", "size", "angle", "response"))},
        "octave": pa.array(keypoints[:, 5].astype(np.int64).astype(np.int32)),
        "descriptor": pa.FixedSizeListArray.from_arrays(flat, DESCRIPTOR_SIZE),
    }, schema=FEATURES_SCHEMA)


def descriptors(table: pa.Table) -> np.ndarray:
    """The (N, 128) uint8 descriptor matrix of a features table (zero-copy where possible)."""
    col = table.column("descriptor").combine_chunks()
    return np.asarray(col.flatten()).reshape(-1, DESCRIPTOR_SIZE)


def chunk_members(n_items: int, n_chunks: int, chunk: int) -> range:
    """Indices of chunk ``chunk`` when ``n_items`` are cut into ``n_chunks`` contiguous chunks."""
    bounds = np.linspace(0, n_items, n_chunks + 1).round().astype(int)
    return range(int(bounds[chunk]), int(bounds[chunk + 1]))


def sift_images(images_dir: str | os.PathLike, names: Sequence[str], camera: Camera, sift: dict,
                label: str = "SIFT") -> pa.Table:
    """SIFT (config section ``features.sift``) on the named images of ``images_dir``, in order,
    as one features table; every image is fully checked before the first is processed."""
    for name in names:
        probe_image(Path(images_dir) / name, camera)
    detector = sift_detector(sift)
    tables = [features_table(name, *detect(detector, read_gray(Path(images_dir) / name, camera)))
              for name in progress(names, len(names), label)]
    return pa.concat_tables(tables) if tables else FEATURES_SCHEMA.empty_table()


def keypoints_per_image(table: pa.Table, names: Sequence[str]) -> np.ndarray:
    """Keypoints of each image of ``names`` in a features table (0 for an image without any)."""
    per_image = dict(zip(*np.unique(table.column("image").to_numpy(zero_copy_only=False), return_counts=True)))
    return np.array([per_image.get(n, 0) for n in names])


def gather_chunks(chunks: Sequence[tuple[str, pa.Table, dict]]) -> tuple[pa.Table, dict]:
    """The (path, table, provenance record) chunks as one table and one record holding every
    chunk's inputs; a chunk made with other parameters or package versions is an error."""
    first = chunks[0][2]
    for path, _, record in chunks[1:]:
        if record["params"] != first["params"] or record["versions"] != first["versions"]:
            raise RuntimeError(f"{path}: made with other parameters or versions than the other chunks")
    inputs = {key: value for _, _, record in chunks for key, value in record["inputs"].items()}
    table = pa.concat_tables([table for _, table, _ in chunks])
    return table, {**first, "inputs": dict(sorted(inputs.items()))}
