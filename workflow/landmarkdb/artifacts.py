"""Parquet artifacts with provenance, written atomically.

Every table the pipeline writes carries, in its schema metadata under ``landmarkdb``, the stage
that produced it, the parameters it used, the SHA-256 of each input and the package versions.
No timestamps: the same inputs and parameters give byte-identical files.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import platform
import tempfile
from collections.abc import Iterator, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .errors import InputError

PROVENANCE_KEY = b"landmarkdb"
_PACKAGES = ("landmarkdb", "numpy", "scipy", "opencv-contrib-python-headless", "pycolmap",
             "pyarrow", "networkx", "numba")


def package_versions() -> dict[str, str]:
    """Installed versions of the packages whose behaviour shapes our outputs."""
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def checksum(path: str | os.PathLike) -> str:
    """SHA-256 of a file, or of a directory's sorted relative paths and file contents."""
    p = Path(path)
    h = hashlib.sha256()
    if p.is_dir():
        for f in sorted(q for q in p.rglob("*") if q.is_file()):
            h.update(f.relative_to(p).as_posix().encode() + b"\0")
            h.update(bytes.fromhex(checksum(f)))
        return h.hexdigest()
    with open(p, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it into place only if the block succeeds."""
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp_path, dest)
    finally:
        tmp_path.unlink(missing_ok=True)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Atomically write a text file (CSV, YAML, JSON, Markdown)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def provenance(stage: str, params: Mapping[str, Any], inputs: Mapping[str, str | os.PathLike]) -> dict:
    """The provenance record stored with an artifact."""
    return {
        "stage": stage,
        "params": json.loads(json.dumps(params, sort_keys=True, default=str)),
        "inputs": {name: {"path": str(p), "sha256": checksum(p)} for name, p in sorted(inputs.items())},
        "versions": package_versions(),
    }


def write_parquet(
    table: pa.Table,
    path: str | os.PathLike,
    *,
    stage: str,
    params: Mapping[str, Any],
    inputs: Mapping[str, str | os.PathLike] | None = None,
    record: dict | None = None,
) -> None:
    """Write ``table`` atomically with provenance (``record`` if given, else built from the rest)."""
    prov = record if record is not None else provenance(stage, params, inputs or {})
    meta = dict(table.schema.metadata or {})
    meta[PROVENANCE_KEY] = json.dumps(prov, sort_keys=True).encode()
    table = table.replace_schema_metadata(meta)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")


def read_parquet(path: str | os.PathLike, columns: list[str] | None = None,
                 schema: pa.Schema | None = None) -> pa.Table:
    """Read a Parquet artifact; a missing file or column is an InputError naming it.

    With ``schema`` (e.g. the writer's), every column read that it names is cast to its type, so
    a table made elsewhere (int64 ids, a variable-size descriptor list) is accepted where the
    values fit, and an InputError names the column whose values do not.
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file not found")
    try:
        names = pq.read_schema(p).names
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(p, f"not a readable Parquet file ({exc})") from None
    missing = [c for c in columns or [] if c not in names]
    if missing:
        raise InputError(p, f"missing column(s) {', '.join(missing)}")
    try:
        table = pq.read_table(p, columns=columns)
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(p, f"not a readable Parquet file ({exc})") from None
    return table if schema is None else _cast(table, schema, p)


def _cast(table: pa.Table, schema: pa.Schema, source: Path) -> pa.Table:
    """``table`` with the columns that ``schema`` names cast (safely) to the schema's types."""
    for i, name in enumerate(table.column_names):
        if name not in schema.names:
            continue
        col, want = table.column(i), schema.field(name).type
        if col.type == want:
            continue
        try:
            table = table.set_column(i, name, col.cast(want))
        except (pa.ArrowInvalid, pa.ArrowNotImplementedError, pa.ArrowTypeError) as exc:
            raise InputError(source, f"column '{name}' has type {col.type}, which cannot be read "
                                     f"as {want} ({exc})") from None
    return table


def read_provenance(path: str | os.PathLike) -> dict:
    """The provenance record of an artifact written by :func:`write_parquet`."""
    meta = pq.read_schema(path).metadata or {}
    if PROVENANCE_KEY not in meta:
        raise InputError(path, "has no landmarkdb provenance metadata")
    return json.loads(meta[PROVENANCE_KEY])
