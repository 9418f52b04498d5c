"""The one reader of user-supplied tables: CSV and small YAML files, checked at the edge.

Every table a user brings (a dataset's poses.csv and camera.yaml, a query set's poses.csv, a
recorded trajectory's rig.yaml, images.csv and frames.csv, an importer's text files) is read
here, so that all of them get the same guarantees:

- UTF-8 with or without a byte order mark; another encoding names the file and line;
- the line of every message is the line an editor shows (blank lines are skipped but counted);
- integers are range-checked (32 bits unless a column says otherwise) and every number is
  finite and within ``MAX_MAGNITUDE`` (metres, degrees: a 1e300 is a typo, not a place);
- a file name in a table is a plain name inside the folder it belongs to (:func:`member`);
- rows that repeat a key are an error naming both lines (:func:`unique_rows`);
- no message echoes more than ``errors.ECHO_LIMIT`` characters of a value;
- YAML is safe, small, without anchors or aliases and without duplicate keys.

Any problem is an :class:`InputError` naming the file, the line and the column or key.
"""

from __future__ import annotations

import csv
import io
import math
import os
import re
import stat
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from .errors import InputError, shown

INT32 = (-(2**31), 2**31 - 1)
MAX_MAGNITUDE = 1e6  # largest |value| of a number in a user table (metres, degrees, pixels)
MAX_TEXT_BYTES = 256 * 1024 * 1024  # a text table larger than this is not one of ours
MAX_YAML_NODES = 1000
NAME_MAX = 255  # bytes of a file name (Linux, macOS, Windows)


def read_text(path: str | os.PathLike, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """A regular text file as UTF-8 (a byte order mark is dropped). Another encoding is an
    InputError naming the file and the line of the first byte that is not UTF-8; a file that is
    not a regular file (a folder, a device, a FIFO) or larger than ``max_bytes`` is refused
    before it is read."""
    p = Path(path)
    data = read_bytes(p, max_bytes)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise InputError(p, f"line {line}: byte 0x{data[exc.start]:02x} is not UTF-8; save the file as "
                            "UTF-8 (e.g. iconv -f latin1 -t utf-8)") from None


def read_bytes(path: str | os.PathLike, max_bytes: int) -> bytes:
    """The bytes of a regular file of at most ``max_bytes`` (links followed), else an InputError."""
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError(p, "file not found") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(p, "is not a regular file")
    if st.st_size > max_bytes:
        raise InputError(p, f"is {st.st_size} bytes, more than the {max_bytes} a file of its kind may have")
    with open(p, "rb") as fh:
        return fh.read(max_bytes + 1)[:max_bytes]


def csv_rows(p: Path) -> tuple[list[str], list[dict], list[int]]:
    """Header, rows and each row's line number (blank lines are skipped but counted)."""
    reader = csv.DictReader(io.StringIO(read_text(p), newline=""))
    rows, lines = [], []
    try:
        header = [h.strip() for h in reader.fieldnames or []]
        reader.fieldnames = header
        for row in reader:
            rows.append(row)
            lines.append(reader.line_num)
    except csv.Error as exc:
        raise InputError(p, f"line {reader.line_num}: not valid CSV ({shown(str(exc))})") from None
    return header, rows, lines


@dataclass(frozen=True)
class Column:
    """A typed column of a CSV table: ``kind`` str, int or float; ``low`` .. ``high`` bound an
    int (default: 32 bits) or a float (default: +-MAX_MAGNITUDE; a float is also finite); an
    ``optional`` column's empty value reads as None (NaN for a float)."""

    name: str
    kind: type = str
    optional: bool = False
    low: float | None = None
    high: float | None = None

    def bounds(self) -> tuple[float, float]:
        lo, hi = INT32 if self.kind is int else (-MAX_MAGNITUDE, MAX_MAGNITUDE)
        return (lo if self.low is None else self.low), (hi if self.high is None else self.high)


def csv_columns(path: str | os.PathLike, columns: Sequence[Column]) -> tuple[dict[str, list], list[int]]:
    """The columns of a CSV file that must have ``columns`` (others are ignored), every value
    parsed to its column's type, and each row's line in the file (module doc)."""
    p = Path(path)
    header, rows, lines = csv_rows(p)
    missing = [c.name for c in columns if c.name not in header]
    if missing:
        raise InputError(p, f"missing column(s) {', '.join(missing)} (need "
                            f"{', '.join(c.name for c in columns)})")
    return parse_columns(p, rows, lines, columns), lines


def parse_columns(p: Path, rows: list[dict], lines: list[int], columns: Sequence[Column]) -> dict[str, list]:
    """The values of ``columns`` in ``rows`` (read from ``p`` at ``lines``), typed and checked."""
    data: dict[str, list] = {c.name: [] for c in columns}
    for n, row in zip(lines, rows):
        for c in columns:
            data[c.name].append(value(p, f"line {n}: column '{c.name}'", c, row.get(c.name)))
    return data


def value(p: Path, where: str, c: Column, text: str | None):
    """One cell's text parsed as column ``c`` says; ``where`` starts every message."""
    text = (text or "").strip()
    if not text and c.optional:
        return math.nan if c.kind is float else None
    if c.kind is str:
        if not text:
            raise InputError(p, f"{where} is empty")
        return text
    if c.kind is int:
        try:
            v = int(text)
        except ValueError:  # also a number of more than 4300 digits
            raise InputError(p, f"{where} must be an integer, got {shown(text)}") from None
    else:
        try:
            v = float(text)
        except ValueError:
            raise InputError(p, f"{where} must be a number, got {shown(text)}") from None
        if not math.isfinite(v):
            raise InputError(p, f"{where} is not finite ({shown(text)})")
    return in_bounds(p, where, v, *c.bounds())


def in_bounds(p: Path, where: str, v, low: float, high: float):
    """``v`` if ``low <= v <= high``, else an InputError naming ``where``."""
    if not low <= v <= high:
        lo, hi = (f"{b}" if isinstance(b, int) else f"{b:g}" for b in (low, high))
        raise InputError(p, f"{where} = {shown(v)} is out of range ({lo}..{hi})")
    return v


def number(p: Path, where: str, v, low: float = -MAX_MAGNITUDE, high: float = MAX_MAGNITUDE) -> float:
    """A YAML value that must be a finite number in ``low`` .. ``high`` (not a string, not a bool)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise InputError(p, f"{where} must be a number, got {shown(v)}")
    if not math.isfinite(v):
        raise InputError(p, f"{where} must be finite, got {shown(v)}")
    return float(in_bounds(p, where, v, low, high))


def member(folder: str | os.PathLike, name: str, source: str | os.PathLike, where: str) -> Path:
    """``folder / name`` for a file name read from ``source`` (``where``: its line and column).

    The name must be a plain file name inside ``folder``: not absolute, no folder separator,
    not ``.`` or ``..``, no NUL, at most NAME_MAX bytes; anything else would let a table reach a
    file outside its own folder. (A file in ``folder`` may itself be a link, as ``--symlink``
    imports make.)
    """
    bad = (not name or name in (".", "..") or "/" in name or "\\" in name or "\0" in name
           or os.path.isabs(name) or len(os.fsencode(name)) > NAME_MAX)
    if bad:
        raise InputError(source, f"{where}: {shown(name)} is not a plain file name inside "
                                 f"{Path(folder)}/ (no folders, no '..', at most {NAME_MAX} bytes)")
    return Path(folder) / name


def unique_rows(source: str | os.PathLike, lines: Sequence[int], keys: Iterable, what: str) -> None:
    """Every key (e.g. an image name, a (frame, camera) pair) occurs once; else an InputError
    naming the line of the repeat and of the first."""
    seen: dict = {}
    for n, key in zip(lines, keys):
        if key in seen:
            raise InputError(source, f"line {n}: {what} {shown(key)} is listed twice (first on line "
                                     f"{seen[key]})")
        seen[key] = n


class _StrictLoader(yaml.SafeLoader):
    """Safe YAML loading: duplicate keys are errors, and numbers in exponent notation without a
    dot (``1e+308``, YAML 1.2) are floats, as a user means them."""

    def construct_mapping(self, node, deep=False):
        seen: dict = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            line = key_node.start_mark.line + 1
            if key in seen:
                raise ValueError(f"line {line}: key {shown(key)} is given twice (first on line {seen[key]})")
            seen[key] = line
        return super().construct_mapping(node, deep)


_StrictLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", re.compile(r"^[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def load_bounded_yaml(path: str | os.PathLike, max_bytes: int, max_nodes: int = MAX_YAML_NODES):
    """A small YAML document, loaded safely and bounded: at most ``max_bytes`` and ``max_nodes``
    tokens, no anchors or aliases (a "billion laughs" document expands them exponentially), no
    duplicate keys. Any violation is an InputError naming the file (and line)."""
    p = Path(path)
    text = read_text(p, max_bytes)
    try:
        for n, token in enumerate(yaml.scan(text, Loader=yaml.SafeLoader)):
            if isinstance(token, (yaml.AnchorToken, yaml.AliasToken)):
                raise InputError(p, f"line {token.start_mark.line + 1}: YAML anchors and aliases "
                                    "(&name, *name) are not allowed here")
            if n > max_nodes:
                raise InputError(p, f"has more than {max_nodes} YAML tokens: not a file of its kind")
        return yaml.load(text, Loader=_StrictLoader)  # noqa: S506 (a SafeLoader subclass)
    except yaml.YAMLError as exc:
        first = (str(exc).splitlines() or [""])[0]
        raise InputError(p, f"not valid YAML ({shown(first, 120)})") from None
    except ValueError as exc:
        raise InputError(p, str(exc)) from None
