"""Audit a dataset's artifacts: are they what the pipeline made, from what is there now?

For every artifact of ``data/<dataset>/`` (and ``reports/<dataset>/``) one line:

- ``modified``: a Parquet file whose content does not match the digest in its provenance (or
  that has no provenance at all); any other artifact (JSON, HTML, PNG, a COLMAP folder...) whose
  content does not match the digest in its sidecar ``<name>.provenance.json``, or that has none;
- ``missing``: the workflow for this dataset would make it, and it is not there;
- ``stale``: an input recorded in its provenance is gone or has another checksum now, an input
  of it (recorded, or of its rule) is itself modified or stale, it was made with other config
  values than the config in force ("made with filter.min_poses 16, config says 4"), or Snakemake
  would rerun it (parameters in ``config.yaml``, the rule's code or its input files changed since
  it was made: ``snakemake --detailed-summary``);
- ``ok``: none of these.

A ``modified`` artifact may also be one found at another path than it was made for ("made for
path poses/colmap_global.parquet": swapped with another one, or copied there).

Run from anywhere as ``python -m landmarkdb.audit data/<dataset>``: the project is the folder
above ``data/``, and ``config.yaml`` there is the configuration checked against (``--configfile``
adds overlays, any number, later ones over earlier ones, as Snakemake merges them). Exit status 0
only if every line says ok.

The audit is safe on a dataset someone sent: it reads only regular files inside the dataset
folder and ``reports/<dataset>/`` (links followed only where they stay inside), the project's
config and the overlays given, each of bounded size; a recorded input path is looked up inside
the dataset, never followed elsewhere, and a device, FIFO or link out is named, not read.
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from snakemake.utils import update_config

from .artifacts import SIDECAR_SUFFIX, check_readable, checksum, is_sidecar, verify, verify_file
from .binding import config_mismatch, resolve
from .errors import InputError, shown
from .reader import read_text

RANK = {"ok": 0, "stale": 1, "missing": 2, "modified": 3}
_SNAKEMAKE_OK = {"ok", "removed temp file", "protected output"}  # summary states that need no rerun
MAX_CONFIG_BYTES = 16 * 1024 * 1024  # config.yaml and an overlay


@dataclass
class Entry:
    status: str = "ok"
    reasons: list[str] = field(default_factory=list)
    inputs: list[str] = field(default_factory=list)  # recorded inputs, relative to the project

    def mark(self, status: str, reason: str) -> None:
        if RANK[status] > RANK[self.status]:
            self.status = status
        self.reasons.append(reason)


def _relative(path: Path, root: Path) -> str:
    try:
        return path.resolve().relative_to(root).as_posix()
    except ValueError:
        return str(path)


def summary_command(dataset: str, overlays: list[str]) -> list[str]:
    """The ``snakemake --detailed-summary`` command line for a dataset and its config overlays."""
    exe = Path(sys.executable).with_name("snakemake")
    args = [str(exe), "--detailed-summary", "--cores", "1", "--config", f"dataset={dataset}"]
    if overlays:  # one flag for all: a repeated --configfile keeps only its last files
        args += ["--configfile", *overlays]
    return args


def snakemake_summary(root: Path, dataset: str, overlays: list[str]) -> dict[str, tuple[str, list[str]]]:
    """Output file -> (Snakemake's status for it, its input files) in project ``root``
    (``snakemake --detailed-summary``)."""
    run = subprocess.run(summary_command(dataset, overlays), cwd=root, capture_output=True, text=True,
                         timeout=600)
    if run.returncode != 0:
        last = (run.stderr.strip().splitlines() or ["(no message)"])[-1]
        raise InputError(root / "Snakefile", f"snakemake --summary failed: {last}")
    lines = [line for line in run.stdout.splitlines() if "\t" in line]
    rows = list(csv.DictReader(lines, delimiter="\t"))
    return {r["output_file"]: (r["status"], [f for f in (r.get("input-file(s)") or "").split(",")
                                             if f and f != "-"])
            for r in rows if r.get("output_file")}


def load_config(root: Path, dataset: str, overlays: list[str]) -> dict:
    """The config a run with these overlays sees: config.yaml, each overlay merged over it in
    order (nested keys merged, as Snakemake does), and the dataset."""
    config: dict = {}
    for path in [root / "config.yaml", *(root / o for o in overlays)]:
        try:
            doc = yaml.safe_load(read_text(path, MAX_CONFIG_BYTES))
        except yaml.YAMLError as exc:
            raise InputError(path, f"not valid YAML ({str(exc).splitlines()[0]})") from None
        if not isinstance(doc, dict):
            raise InputError(path, "must hold a YAML mapping of config keys")
        update_config(config, doc)
    config["dataset"] = dataset
    return config


def _files(folder: Path, suffix: str) -> list[Path]:
    """Files (and links, devices, FIFOs) below ``folder`` ending in ``suffix``, without following
    links to folders and without hidden folders."""
    out = []
    for top, dirs, names in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        out += [Path(top) / n for n in names if n.endswith(suffix) and not n.startswith(".")]
    return sorted(out)


def audit(dataset_dir: str | Path, overlays: list[str] | None = None) -> dict[str, Entry]:
    """Status of every artifact of a dataset folder, keyed by path relative to the project."""
    ds = Path(dataset_dir).resolve()
    if not ds.is_dir():
        raise InputError(dataset_dir, "dataset folder not found")
    root, name = ds.parent.parent, ds.name
    if ds.parent.name != "data" or not (root / "Snakefile").is_file():
        raise InputError(dataset_dir, "not a dataset folder data/<dataset>/ of a landmarkdb project")
    overlays = overlays or []
    config = load_config(root, name, overlays)
    reports = (root / "reports" / name).resolve()
    within = [ds, reports]
    entries: dict[str, Entry] = {}
    hashes: dict[Path, str | Exception] = {}
    scope = (f"data/{name}/", f"reports/{name}/")
    for path, (state, inputs) in snakemake_summary(root, name, overlays).items():
        if not path.startswith(scope) or state == "removed temp file":
            continue
        e = entries.setdefault(path, Entry())
        e.inputs += inputs
        if state == "missing":
            e.mark("missing", "not made yet")
        elif state not in _SNAKEMAKE_OK:
            e.mark("stale", f"snakemake: {state}")
    for f in _files(ds, ".parquet"):
        e = entries.setdefault(_relative(f, root), Entry())
        prov = _checked(e, lambda p: check_readable(p, within) or verify(p), f,
                        "no landmarkdb provenance (made elsewhere, or its metadata was removed)", config)
        if prov is None:
            continue
        for key, rec in sorted(prov.get("inputs", {}).items()):
            if not isinstance(rec, dict) or not isinstance(rec.get("path"), str):
                e.mark("modified", f"input {key} is recorded without a path")
                continue
            p = resolve(rec["path"], ds, reports)
            if p is None:
                e.mark("modified", f"input {key} is recorded as {shown(rec['path'], 120)}, outside the "
                                   "dataset (not read)")
                continue
            e.inputs.append(_relative(p, root))
            if not os.path.lexists(p):
                e.mark("stale", f"input {key} ({rec['path']}) is gone")
                continue
            if p not in hashes:  # each input hashed once (the images feed many artifacts)
                try:
                    hashes[p] = checksum(p, within=within)
                except (InputError, OSError) as exc:
                    hashes[p] = exc
            if isinstance(hashes[p], Exception):
                e.mark("stale", f"input {key}: {str(hashes[p]).split(': ', 1)[-1]}")
                continue
            changed = hashes[p] != rec.get("sha256")
            if changed:
                e.mark("stale", f"input {key} ({rec['path']}) changed since it was made")
    _check_sidecars(entries, root, [ds, reports], config)
    _propagate(entries)
    return entries


def _checked(e: Entry, check, path: Path, unrecorded: str, config: dict) -> dict | None:
    """``check(path)``'s provenance or digest record; None, with ``e`` marked modified, if the
    content does not match it or there is none (``unrecorded`` says why). A record made with
    other config values than ``config`` marks ``e`` stale."""
    try:
        record = check(path)
    except InputError as exc:
        e.mark("modified", str(exc).split(": ", 1)[1].split(";")[0])
        return None
    except OSError as exc:
        e.mark("modified", f"cannot be read: {exc.strerror or exc}")
        return None
    if record is None:
        e.mark("modified", unrecorded)
        return None
    mismatch = config_mismatch(record.get("config") or {}, config)
    if mismatch:
        e.mark("stale", mismatch)
    return record


def _check_sidecars(entries: dict[str, Entry], root: Path, folders: list[Path], config: dict) -> None:
    """Digest of every artifact that is not Parquet: those Snakemake lists, and any other that has a
    sidecar in ``folders`` (the dataset's and its reports'; e.g. a COLMAP export written into the
    dataset folder). Nothing outside ``folders`` is read."""
    paths = {Path(root / p) for p, e in entries.items()
             if not p.endswith(".parquet") and e.status != "missing"}
    for folder in folders:
        if folder.is_dir():
            paths |= {f.with_name(f.name[: -len(SIDECAR_SUFFIX)]) for f in _files(folder, SIDECAR_SUFFIX)}
    ds, reports = folders
    for path in sorted(paths):
        if is_sidecar(path):
            continue
        e = entries.setdefault(_relative(path, root), Entry())
        if not os.path.lexists(path):
            e.mark("missing", "its digest record is there, the artifact is not")
            continue
        record = _checked(e, lambda p: verify_file(p, folders), path,
                          f"no digest recorded (no {path.name}{SIDECAR_SUFFIX} beside it)", config)
        if record is None:
            continue
        refs = [p for p in record.get("inputs", []) if isinstance(p, str)]
        outside = [p for p in refs if resolve(p, ds, reports) is None]
        if outside:
            e.mark("modified", f"records an input {shown(outside[0], 120)} outside the dataset (not read)")
        e.inputs += [_relative(resolve(p, ds, reports), root) for p in refs if p not in outside]


def _artifact_of(inp: str, entries: dict[str, Entry]) -> str | None:
    """The artifact an input path belongs to: itself, or the folder artifact holding it (a COLMAP
    component's database lies in the checkpoint's ``colmap/databases`` folder)."""
    parts = inp.split("/")
    return next(("/".join(parts[:n]) for n in range(len(parts), 0, -1) if "/".join(parts[:n]) in entries),
                None)


def _propagate(entries: dict[str, Entry]) -> None:
    """An artifact made from a modified or stale one is stale too (to a fixed point)."""
    changed = True
    while changed:
        changed = False
        for path, e in entries.items():
            for inp in e.inputs:
                art = _artifact_of(inp, entries)
                up = entries[art] if art is not None and art != path else None
                if up is not None and up.status in ("modified", "stale") and e.status == "ok":
                    e.mark("stale", f"made from {inp}, which is {up.status}")
                    changed = True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m landmarkdb.audit", description=__doc__.split("\n")[0])
    ap.add_argument("dataset_dir", help="a dataset folder of a project, e.g. data/room")
    ap.add_argument("--configfile", "--configfiles", nargs="+", action="extend", default=[],
                    help="config overlays the run used, in its order (as snakemake --configfile: "
                         "one flag with several files, or the flag repeated), relative to the project")
    args = ap.parse_args(argv)
    try:
        entries = audit(args.dataset_dir, args.configfile)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    width = max((len(p) for p in entries), default=0)
    for path in sorted(entries):
        e = entries[path]
        print(f"{e.status:<8} {path:<{width}}  {'; '.join(dict.fromkeys(e.reasons))}".rstrip())
    bad = {s: sum(e.status == s for e in entries.values()) for s in RANK if s != "ok"}
    print(f"{len(entries)} artifacts: " + (", ".join(f"{n} {s}" for s, n in bad.items() if n) or "all ok"))
    return 1 if any(bad.values()) else 0


if __name__ == "__main__":
    sys.exit(main())
