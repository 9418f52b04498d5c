"""The edge between a Snakemake ``script:`` and the pure package: logging, containment, clean failures.

A stage script reads its inputs with :func:`artifacts.read_parquet` (or ``read_provenance``),
which verify each artifact's content digest, and writes with :func:`artifacts.write_parquet` /
``write_text`` / ``atomic_path``, which are atomic, record the digest and honour the umask; then
``stage.run(snakemake, main)`` is all the rest: every input and output path is checked to stay
inside the project's folders first, every input is checked against its digest (sidecar or Parquet
provenance), its place in the dataset and the config values it was made with (a replayed output of
another parameter value is refused: :mod:`binding`), every output records the config values of the
job's params, each output that is not Parquet gets its sidecar once the job has written it
(:func:`artifacts.record_digest`), and any user error (bad input, a modified artifact, a file
system error) ends as one message naming the file, exit status 1, no traceback.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from . import logs
from .artifacts import record_digest, regenerate_hint, sidecar, verify, verify_file
from .binding import config_mismatch, config_record, job_config
from .errors import InputError

WRITABLE = ("data", "reports")  # the folders of a project that stages write into


def contained(path: str | os.PathLike, roots: Iterable[str | os.PathLike], what: str) -> Path:
    """``path`` resolved (links followed); an InputError unless it lies inside one of ``roots``."""
    p = Path(path)
    resolved = p.resolve()
    allowed = [Path(r).resolve() for r in roots]
    if not any(resolved == r or r in resolved.parents for r in allowed):
        names = " or ".join(f"{Path(r)}/" for r in roots)
        raise InputError(p, f"{what} path resolves to {resolved}, outside {names}")
    return resolved


def check_paths(inputs: Iterable[str], outputs: Iterable[str], root: str | os.PathLike = ".") -> None:
    """Outputs inside ``root``/data or ``root``/reports, links followed; inputs too, but as
    written, without ``..`` and without following links (a dataset's images may be links to the
    photographs: ``colmap_io import --symlink``)."""
    roots = [Path(root) / name for name in WRITABLE]
    for path in outputs:
        contained(path, roots, "output")
    lexical = [Path(os.path.abspath(r)) for r in roots]
    for path in inputs:
        p = Path(path)
        a = Path(os.path.abspath(p))
        if ".." in p.parts or not any(r in a.parents for r in lexical):
            raise InputError(p, f"input path lies outside {' or '.join(f'{r}/' for r in WRITABLE)}")


def _paths(files: Any) -> list[str]:
    out = []
    for f in files:
        out += [str(x) for x in f] if isinstance(f, (list, tuple)) else [str(f)]
    return out


def _verify_inputs(inputs: Iterable[str], config: dict | None) -> None:
    """Check every input against its digest (sidecar or Parquet provenance), its place, and the
    config values it was made with against ``config`` (the run's). A file inside a folder
    artifact (a COLMAP component's database in the checkpoint's ``colmap/databases``) is checked
    through the folder's sidecar."""
    checked: set[Path] = set()
    for path in dict.fromkeys(inputs):
        p = Path(path)
        if p.suffix == ".parquet":
            owner, record = p, verify(p) if p.is_file() else None
        else:
            owner = next((q for q in (p, *(q for q in p.parents if q.name)) if sidecar(q).is_file()), p)
            if owner in checked:
                continue
            record = verify_file(owner)
        checked.add(owner)
        mismatch = config_mismatch(record.get("config") or {}, config) if record and config else None
        if mismatch:
            raise InputError(owner, f"was {mismatch} (put in place of the current output?); "
                                    f"{regenerate_hint(owner)}")


def _drop_sidecars(outputs: Iterable[str]) -> None:
    for path in outputs:
        sidecar(path).unlink(missing_ok=True)


def run(snakemake: Any, main: Callable[[Any], None]) -> None:
    """Run ``main(snakemake)`` with its log set up; a user error becomes one message and exit 1.

    Snakemake removes the outputs of a failed job, and every writer in this package is atomic, so
    a failure leaves no partial artifact behind.
    """
    log = logs.setup(snakemake.log[0] if len(snakemake.log) else None)
    start = time.perf_counter()
    try:
        inputs, outputs = _paths(snakemake.input), _paths(snakemake.output)
        check_paths(inputs, outputs)
        config = getattr(snakemake, "config", None)
        _verify_inputs(inputs, config)
        others = [o for o in outputs if Path(o).suffix != ".parquet"]
        _drop_sidecars(others)  # an old sidecar describes the old output
        params = getattr(snakemake, "params", None)
        made_with = config_record(params.items(), config) if params is not None and config else None
        try:
            with job_config(made_with):
                main(snakemake)
                for path in others:
                    record_digest(path, getattr(snakemake, "rule", "stage"), inputs=inputs)
        except BaseException:  # Snakemake removes the outputs of a failed job; their sidecars go too
            with contextlib.suppress(OSError):  # the job's own error is the one to report
                _drop_sidecars(others)
            raise
    except InputError as exc:
        log.error("%s", exc)
        sys.exit(1)
    except OSError as exc:  # a dangling link, a folder without permission, a full disk
        log.error("%s: %s", exc.filename or "(file system)", exc.strerror or exc)
        sys.exit(1)
    except Exception:
        log.exception("stage failed")  # the traceback goes to the rule's log as well
        raise
    log.info("done in %.1f s", time.perf_counter() - start)
