"""What an artifact's digest binds it to besides its content: its place and its job's config.

- **Place.** Every artifact records its *dataset key*, its path inside its dataset
  (``data/<d>/poses/ours.parquet`` -> ``poses/ours.parquet``; ``reports/<d>/index.html`` ->
  ``reports/index.html``), and its inputs by theirs. An artifact found at another key was swapped
  or copied there; a copied dataset's records still name its own files.
- **Config.** Every artifact written inside a stage job records the config values that the job's
  params took from the config (:func:`config_record`); a later job or the audit compares them
  with the config in force (:func:`config_mismatch`), so an output of another parameter value
  put in place of the current one is refused, naming the setting.
"""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path, PurePosixPath
from typing import Any

from .errors import shown

TREES = ("data", "reports")  # the project folders that hold one folder per dataset
_JOB: dict | None = None  # the config record of the running stage job (stage.run sets it)


def dataset_key(path: str | os.PathLike) -> str | None:
    """The path of ``path`` inside its dataset (module doc), or None outside any data/<d>/ or
    reports/<d>/ folder. A path below the working directory (a job's: the project root) is
    taken from there; else the last data/ or reports/ folder of the path beside a Snakefile (or
    the last one at all) counts."""
    absolute = Path(os.path.abspath(path))
    cwd = Path(os.getcwd())
    parts = absolute.relative_to(cwd).parts if cwd in absolute.parents else ()
    if not (len(parts) >= 3 and parts[0] in TREES):
        parts = absolute.parts
        starts = [i for i, part in enumerate(parts[:-2]) if part in TREES]
        if not starts:
            return None
        projects = [i for i in starts if (Path(*parts[:i]) / "Snakefile").is_file()]
        parts = parts[(projects or starts)[-1]:]
    rest = PurePosixPath(*parts[2:]).as_posix()
    return rest if parts[0] == "data" else f"reports/{rest}"


def artifact_key(path: str | os.PathLike) -> str:
    """The key an artifact records for itself: its dataset key, else (outside a project) its name."""
    return dataset_key(path) or Path(path).name


def input_ref(path: str | os.PathLike) -> str:
    """How an artifact records one of its inputs: the input's dataset key, else its path as given."""
    return dataset_key(path) or str(path)


def placed_at(recorded: str, path: str | os.PathLike) -> bool:
    """``recorded`` (an artifact's own key) fits the place ``path`` it is read from (outside a
    project only the file name can be compared)."""
    key = dataset_key(path)
    return recorded == key if key is not None else PurePosixPath(recorded).name == Path(path).name


def resolve(ref: str, dataset_dir: Path, reports_dir: Path) -> Path | None:
    """The file a recorded input key names in the dataset ``dataset_dir`` (reports in
    ``reports_dir``); None for a key that is absolute or climbs out with ``..`` (not a key)."""
    parts = PurePosixPath(ref).parts
    if not parts or PurePosixPath(ref).is_absolute() or ".." in parts or "\0" in ref:
        return None
    if parts[0] == "reports":
        return reports_dir.joinpath(*parts[1:])
    return dataset_dir.joinpath(*parts)


# --- config ------------------------------------------------------------------------------------
def _plain(value: Any) -> Any:
    return json.loads(json.dumps(value, sort_keys=True, default=str))


def _paths(config: Mapping, prefix: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    for key, value in config.items():
        yield (*prefix, key), value
        if isinstance(value, Mapping):
            yield from _paths(value, (*prefix, key))


def _within(config_value: Any, value: Any) -> bool:
    """``value`` equals ``config_value``, or is a mapping whose every key matches it there."""
    if isinstance(value, Mapping) and isinstance(config_value, Mapping):
        return all(k in config_value and _within(config_value[k], v) for k, v in value.items())
    return _plain(config_value) == value


def config_record(params: Iterable[tuple[str, Any]], config: Mapping) -> dict[str, Any]:
    """``{"section.key": value}`` of every job param that is a config value: the one config entry
    named like the param (its last key) that holds the param's value (or, for a mapping, every
    key of it). A param that matches no entry or several (a wildcard's value, a derived setting,
    a common name such as ``seed`` with equal values) is not recorded."""
    out = {}
    for name, value in params:
        value = _plain(value)
        found = [".".join(map(str, path)) for path, cv in _paths(config)
                 if path[-1] == name and _within(cv, value)]
        if len(found) == 1:
            out[found[0]] = value
    return out


def config_mismatch(record: Mapping[str, Any], config: Mapping) -> str | None:
    """How the config values recorded by an artifact differ from ``config``: "made with
    filter.min_poses 16, config says 4", or None if they agree."""
    for dotted, value in sorted(record.items()):
        node: Any = config
        for key in dotted.split("."):
            node = node.get(key) if isinstance(node, Mapping) else None
        leaf = _first_difference(node, value, dotted)
        if leaf is not None:
            where, made, now = leaf
            return f"made with {where} {shown(made)}, config says {shown(now)}"
    return None


def _first_difference(now: Any, made: Any, where: str) -> tuple[str, Any, Any] | None:
    if isinstance(made, Mapping) and isinstance(now, Mapping):
        for k in sorted(made):
            leaf = _first_difference(now.get(k), made[k], f"{where}.{k}")
            if leaf is not None:
                return leaf
        return None
    return None if _plain(now) == made else (where, made, now)


@contextlib.contextmanager
def job_config(record: dict | None) -> Iterator[None]:
    """Within the block, every artifact written records ``record`` as its job's config values."""
    global _JOB
    old, _JOB = _JOB, record
    try:
        yield
    finally:
        _JOB = old


def current_job_config() -> dict | None:
    return _JOB
