"""Parquet artifacts with provenance and a digest of their own content, written atomically.

Every table the pipeline writes carries, in its schema metadata under ``landmarkdb``, the stage
that produced it, the parameters it used, the SHA-256 of each input, the package versions and
``content_sha256``: the SHA-256 of the file's data (every byte before the Parquet footer) and of
the rest of the record. The footer, which holds the record, is left out, so the digest does not
depend on itself; the data pages do not depend on the footer, so the same inputs and parameters
still give byte-identical files (no timestamps anywhere). The record also holds the artifact's
path inside its dataset and the config values of the job that wrote it, so the digest binds the
content to both (:mod:`landmarkdb.binding`). :func:`read_parquet` and
:func:`read_provenance` check the digest before anything is used: a table changed after it was
written stops the reader with a message that names the file and how to make it again.

Every other artifact (JSON, HTML, PNG, CSV, a COLMAP database or model folder, an image folder)
has a sidecar ``<name>.provenance.json`` beside it, written by :func:`record_digest` once the
artifact is complete: the stage that made it, its dataset path and job config, and
``content_sha256``, the :func:`checksum` of the file or folder (Snakemake's directory marker
aside) bound to those two. :func:`verify_file` checks it (``stage.run``
does so for every input of a job before the job starts; the JSON readers of the report do it
too), with the same message.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import platform
import re
import stat
import struct
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from .binding import artifact_key, current_job_config, input_ref, placed_at
from .errors import InputError, shown

PROVENANCE_KEY = b"landmarkdb"
DIGEST_KEY = "content_sha256"
ARTIFACT_KEY = "artifact"  # the artifact's own dataset key (binding.dataset_key)
CONFIG_KEY = "config"  # the config values of the job that wrote it (binding.config_record)
SIDECAR_SUFFIX = ".provenance.json"  # beside every artifact that is not Parquet
# Snakemake adds this marker to a directory() output once its job is done: not part of the content
_SNAKEMAKE_MARKER = ".snakemake_timestamp"
_MAX_SIDECAR_BYTES = 1 << 20  # a sidecar is a few short fields and its job's input paths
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


def checksum(path: str | os.PathLike, skip: tuple[str, ...] = (), within: Sequence[Path] | None = None) -> str:
    """SHA-256 of a file, or of a directory's sorted relative paths and file contents (files
    named in ``skip`` left out).

    With ``within`` (folders, resolved) nothing outside them is read (the audit of a dataset
    someone sent): every file, links followed, must resolve inside one of them and be a regular
    file of at most MAX_READ_BYTES, else an InputError names it; nothing waits on a device or FIFO.
    """
    p = Path(path)
    h = hashlib.sha256()
    if within is not None:
        check_readable(p, within)
    if p.is_dir():
        files = (q for q in p.rglob("*") if q.name not in skip and (q.is_file() or within is not None
                                                                     and not q.is_dir()))
        for f in sorted(files):
            h.update(f.relative_to(p).as_posix().encode() + b"\0")
            h.update(bytes.fromhex(checksum(f, within=within)))
        return h.hexdigest()
    with open(p, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


MAX_READ_BYTES = 1 << 32  # the largest file the audit hashes (a COLMAP database is far smaller)


def check_readable(p: Path, within: Sequence[Path]) -> None:
    """``p`` resolves inside ``within`` and is a folder or a regular file of at most MAX_READ_BYTES."""
    resolved = p.resolve()
    if not any(resolved == w or w in resolved.parents for w in within):
        raise InputError(p, f"leads outside the dataset (to {shown(str(resolved), 200)}): not read")
    st = resolved.stat()
    if stat.S_ISDIR(st.st_mode):
        return
    if not stat.S_ISREG(st.st_mode):
        raise InputError(p, "is not a regular file (a device, FIFO or socket): not read")
    if st.st_size > MAX_READ_BYTES:
        raise InputError(p, f"is {st.st_size} bytes, more than the {MAX_READ_BYTES} the audit reads")


def umask_mode(mode: int = 0o666) -> int:
    """``mode`` as the process's umask leaves it (what ``open`` would give a new file)."""
    mask = os.umask(0)
    os.umask(mask)
    return mode & ~mask


def os_reason(exc: OSError) -> str:
    """The system's words for a file system error (also for pyarrow's, which wrap an errno)."""
    found = re.search(r"\[errno (\d+)\]", str(exc))
    return os.strerror(int(found[1])) if found else exc.strerror or str(exc)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; move it into place only if the block succeeds.

    The file gets the permissions of the user's umask (``mkstemp`` alone would give 0600). A
    file system error (full disk, file size limit, read-only or missing folder) becomes an
    InputError naming ``path``; nothing is left behind.
    """
    dest = Path(path)
    tmp_path = None
    try:
        if dest.parent.exists() and not dest.parent.is_dir():
            raise InputError(dest, f"cannot be written: {dest.parent} is not a folder")
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
        os.close(fd)
        tmp_path = Path(tmp)
        yield tmp_path
        with open(tmp_path, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp_path, umask_mode())
        os.replace(tmp_path, dest)
    except OSError as exc:  # pyarrow's write errors are OSErrors too
        raise InputError(dest, f"cannot be written: {os_reason(exc)}") from None
    finally:
        if tmp_path is not None:
            tmp_path.unlink(missing_ok=True)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Atomically write a text file (CSV, YAML, JSON, Markdown)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


# Measured times are no part of a Parquet artifact (they would differ on every run and break
# "same config, same bytes"): a table whose rows were timed gets a sidecar
# <table>.seconds.json with one number per row, as the other stages' JSON summaries hold theirs.
def seconds_path(table_path: str | os.PathLike) -> str:
    """The timing sidecar of a Parquet table: ``x.parquet`` -> ``x.seconds.json``."""
    return str(Path(table_path).with_suffix(".seconds.json"))


def write_seconds(table_path: str | os.PathLike, seconds, meaning: str, **more) -> None:
    """Write the timing sidecar of ``table_path``: ``seconds[i]`` belongs to the table's row i,
    and so does entry i of every further list in ``more`` (e.g. ``cpu_seconds``)."""
    record = {"meaning": meaning, "seconds": [float(s) for s in seconds]}
    record.update({k: [float(s) for s in v] for k, v in more.items()})
    write_text(seconds_path(table_path), json.dumps(record, allow_nan=False) + "\n")


def read_seconds(table_path: str | os.PathLike, rows: int, key: str = "seconds") -> list[float]:
    """The per-row list ``key`` of ``table_path``'s timing sidecar (``rows`` numbers)."""
    path = seconds_path(table_path)
    try:
        values = json.loads(Path(path).read_text())[key]
    except FileNotFoundError:
        raise InputError(path, "missing (rerun the stage that wrote the table)") from None
    except (ValueError, KeyError, TypeError):
        raise InputError(path, f'not a timing sidecar (JSON with a "{key}" list)') from None
    if not isinstance(values, list) or len(values) != rows \
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise InputError(path, f'"{key}" must be a list of {rows} numbers, one per row of the table')
    return [float(v) for v in values]


def read_json(path: str | os.PathLike) -> dict:
    """A JSON object (metrics.json), checked against its digest sidecar if it has one; unreadable,
    modified or not an object is an InputError naming the file."""
    verify_file(path)
    try:
        value = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(path, f"not a readable JSON file ({exc})") from None
    if not isinstance(value, dict):
        raise InputError(path, "must hold a JSON object")
    return value


def provenance(stage: str, params: Mapping[str, Any], inputs: Mapping[str, str | os.PathLike]) -> dict:
    """The provenance record stored with an artifact."""
    return {
        "stage": stage,
        "params": json.loads(json.dumps(params, sort_keys=True, default=str)),
        "inputs": {name: {"path": input_ref(p), "sha256": checksum(p)} for name, p in sorted(inputs.items())},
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
    artifact: str | None = None,
) -> None:
    """Write ``table`` atomically with provenance (``record`` if given, else built from the rest),
    bound to its dataset key (``artifact``, else :func:`binding.artifact_key` of ``path``) and to
    the config values of the job writing it (:mod:`landmarkdb.binding`)."""
    prov = dict(record if record is not None else provenance(stage, params, inputs or {}))
    prov.pop(DIGEST_KEY, None)  # a record copied from another artifact (features_gather)
    prov.pop(CONFIG_KEY, None)
    prov[ARTIFACT_KEY] = artifact or artifact_key(path)
    if current_job_config() is not None:
        prov[CONFIG_KEY] = current_job_config()
    body = _draft_body_sha256(_with_record(table, prov))
    prov[DIGEST_KEY] = _digest(body, prov)
    with atomic_path(path) as tmp:
        pq.write_table(_with_record(table, prov), tmp, compression="zstd")
        if _body_sha256(tmp).digest() != body.digest():
            raise RuntimeError(f"{path}: the Parquet writer gave other data with the digest in place")


def _with_record(table: pa.Table, prov: Mapping[str, Any]) -> pa.Table:
    meta = dict(table.schema.metadata or {})
    meta[PROVENANCE_KEY] = json.dumps(prov, sort_keys=True).encode()
    return table.replace_schema_metadata(meta)


class _HashSink(io.RawIOBase):
    """A write-only file that only hashes what is written to it."""

    def __init__(self) -> None:
        super().__init__()
        self.sha256 = hashlib.sha256()

    def writable(self) -> bool:
        return True

    def write(self, data) -> int:
        self.sha256.update(data)
        return len(data)


def _draft_body_sha256(table: pa.Table) -> Any:
    """SHA-256 of the bytes before the footer of ``table`` written as by :func:`write_parquet`:
    everything the writer has emitted once the table is written and before it closes."""
    sink = _HashSink()
    writer = pq.ParquetWriter(sink, table.schema, compression="zstd")
    try:
        writer.write_table(table)
        body = sink.sha256.copy()
    finally:
        writer.close()
    return body


def _body_sha256(path: str | os.PathLike) -> Any:
    """SHA-256 object fed with the bytes of a Parquet file before its footer."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        size = fh.seek(0, os.SEEK_END)
        if size < 12:
            raise InputError(path, "not a readable Parquet file (too short)")
        fh.seek(size - 8)
        (footer,) = struct.unpack("<I", fh.read(4))
        left = size - 8 - footer
        if left < 4:
            raise InputError(path, "not a readable Parquet file (bad footer length)")
        fh.seek(0)
        while left > 0:
            block = fh.read(min(left, 1 << 20))
            if not block:
                raise InputError(path, "not a readable Parquet file (shorter than it says)")
            h.update(block)
            left -= len(block)
    return h


def _digest(body_sha256: Any, prov: Mapping[str, Any]) -> str:
    """The content digest: the data's SHA-256 and the provenance record without the digest."""
    rest = {k: v for k, v in prov.items() if k != DIGEST_KEY}
    h = hashlib.sha256(body_sha256.digest())
    h.update(json.dumps(rest, sort_keys=True).encode())
    return h.hexdigest()


def check_place(path: Path, record: Mapping[str, Any], where: str) -> None:
    """The artifact's recorded dataset key fits the place it is read from, else an InputError:
    it was swapped with another artifact, or copied or moved from elsewhere."""
    recorded = record.get(ARTIFACT_KEY)
    if not isinstance(recorded, str):
        raise InputError(path, f"{where} records no artifact path (written by an older landmarkdb, "
                               f"or edited); {regenerate_hint(path)}")
    if not placed_at(recorded, path):
        raise InputError(path, f"was made for path {shown(recorded, 200)}, not for this one (swapped with "
                               f"another artifact, or copied from elsewhere); {regenerate_hint(path)}")


def regenerate_hint(path: str | os.PathLike) -> str:
    """How to make an artifact of the pipeline again (a data/<dataset>/... path)."""
    parts = Path(path).parts
    dataset = parts[parts.index("data") + 1] if "data" in parts[:-2] else None
    config = f" --config dataset={dataset}" if dataset and dataset != "sim" else ""
    return f"make it again with: snakemake --cores 2 --forcerun {path}{config}"


_VERIFIED: dict[tuple[str, int, int], dict | None] = {}


def verify(path: str | os.PathLike) -> dict | None:
    """The provenance record of a Parquet artifact after checking its content digest; None for a
    table without landmarkdb provenance (made elsewhere: it is taken as it is).

    A record without digest, or a digest that does not match, is an InputError naming the file
    and how to make it again. Each file is hashed once per process (keyed by size and mtime).
    """
    p = Path(path)
    try:
        st = p.stat()
        key = (str(p.resolve()), st.st_size, st.st_mtime_ns)
        if key in _VERIFIED:
            return _VERIFIED[key]
        meta = pq.read_schema(p).metadata or {}
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError(p, f"not a readable Parquet file ({exc})") from None
    if PROVENANCE_KEY not in meta:
        _VERIFIED[key] = None
        return None
    try:
        prov = json.loads(meta[PROVENANCE_KEY])
    except ValueError:
        raise InputError(p, f"its landmarkdb provenance is not valid JSON; {regenerate_hint(p)}") from None
    if not isinstance(prov, dict) or DIGEST_KEY not in prov:
        raise InputError(p, f"its provenance records no content digest (written by an older "
                            f"landmarkdb, or edited); {regenerate_hint(p)}")
    if _digest(_body_sha256(p), prov) != prov[DIGEST_KEY]:
        raise InputError(p, f"was modified after it was written (its content does not match the "
                            f"digest in its provenance); {regenerate_hint(p)}")
    check_place(p, prov, "its provenance")
    _VERIFIED[key] = prov
    return prov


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
    verify(p)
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
    """The provenance record of an artifact written by :func:`write_parquet` (digest checked)."""
    if not Path(path).is_file():
        raise InputError(path, "file not found")
    prov = verify(path)
    if prov is None:
        raise InputError(path, "has no landmarkdb provenance metadata")
    return prov


# --- artifacts other than Parquet: a digest sidecar beside each -----------------------------------
def sidecar(path: str | os.PathLike) -> Path:
    """The digest sidecar of a non-Parquet artifact: ``<name>.provenance.json`` beside it."""
    p = Path(path)
    return p.with_name(p.name + SIDECAR_SUFFIX)


def is_sidecar(path: str | os.PathLike) -> bool:
    return Path(path).name.endswith(SIDECAR_SUFFIX)


def record_digest(path: str | os.PathLike, stage: str, remake: str | None = None,
                  inputs: Iterable[str] = ()) -> None:
    """Write the sidecar of a finished artifact (file or folder): its stage, content digest and the
    job's input paths (so the audit finds what it was made from without asking Snakemake), and for
    an artifact that Snakemake does not make, the command that makes it again.

    The sidecar holds nothing that changes between runs, so the same artifact gives the same
    sidecar, byte for byte.
    """
    p = Path(path)
    record: dict[str, Any] = {ARTIFACT_KEY: artifact_key(p), "stage": stage}
    if inputs:
        record["inputs"] = sorted(set(map(input_ref, inputs)))
    if remake is not None:
        record["remake"] = remake
    if current_job_config() is not None:
        record[CONFIG_KEY] = current_job_config()
    record[DIGEST_KEY] = bound_digest(checksum(p, (_SNAKEMAKE_MARKER,)), record)
    write_text(sidecar(p), json.dumps(record, indent=1, sort_keys=True) + "\n")


def bound_digest(content: str, record: Mapping[str, Any]) -> str:
    """A sidecar's digest: the content checksum bound to the artifact's key and job config."""
    bound = {k: record.get(k) for k in (ARTIFACT_KEY, CONFIG_KEY)}
    return hashlib.sha256(bytes.fromhex(content) + json.dumps(bound, sort_keys=True).encode()).hexdigest()


def read_sidecar(path: str | os.PathLike) -> dict | None:
    """The digest record of a non-Parquet artifact; None if it has no sidecar (made elsewhere)."""
    side = sidecar(path)
    if not side.is_file():
        return None
    try:
        if side.stat().st_size > _MAX_SIDECAR_BYTES:
            raise ValueError(f"more than {_MAX_SIDECAR_BYTES} bytes")
        record = json.loads(side.read_text())
    except (OSError, ValueError) as exc:
        raise InputError(side, f"not a readable digest record ({shown(str(exc), 120)}); "
                               f"{regenerate_hint(path)}") from None
    if not isinstance(record, dict) or not isinstance(record.get(DIGEST_KEY), str):
        raise InputError(side, f"records no content digest; {regenerate_hint(path)}")
    return record


def verify_file(path: str | os.PathLike, within: Sequence[Path] | None = None) -> dict | None:
    """The digest record of a non-Parquet artifact after checking its content against it; None
    for one without a sidecar (an input the user brought: taken as it is).

    A missing artifact whose sidecar is there, or a content that does not match, is an
    InputError naming the file and how to make it again. ``within``: as for :func:`checksum`.
    """
    p = Path(path)
    if within is not None and sidecar(p).is_symlink():
        check_readable(sidecar(p), within)
    record = read_sidecar(p)
    if record is None:
        return None
    hint = f"make it again with: {record['remake']}" if "remake" in record else regenerate_hint(p)
    if not p.exists():
        raise InputError(p, f"not found (its digest record {sidecar(p).name} is); {hint}")
    try:
        found = bound_digest(checksum(p, (_SNAKEMAKE_MARKER,), within), record)
    except OSError as exc:
        raise InputError(exc.filename or p, f"cannot be read: {os_reason(exc)}") from None
    if found == record[DIGEST_KEY]:
        check_place(p, record, sidecar(p).name)
    else:
        raise InputError(p, f"was modified after it was written (its content does not match the "
                            f"digest in {sidecar(p).name}); {hint}")
    return record


def verify_artifact(path: str | os.PathLike) -> dict | None:
    """:func:`verify` for a Parquet file, else :func:`verify_file`."""
    return verify(path) if Path(path).suffix == ".parquet" else verify_file(path)
