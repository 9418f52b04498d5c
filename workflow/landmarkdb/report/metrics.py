"""reports/<dataset>/metrics.json: the deep merge of every stage's metrics fragment."""

from __future__ import annotations

import json
import os
from collections.abc import Iterable

from ..artifacts import verify_file
from ..errors import InputError


def deep_merge(base: dict, extra: dict) -> dict:
    """A new dict: ``extra`` merged into ``base``, recursing into dicts present in both and
    concatenating lists present in both (e.g. one ``decomposition`` entry per setting)."""
    out = dict(base)
    for key, value in extra.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        elif isinstance(value, list) and isinstance(out.get(key), list):
            out[key] = out[key] + value
        else:
            out[key] = value
    return out


def merge_fragments(paths: Iterable[str | os.PathLike]) -> dict:
    """Merge the JSON fragments in order (later fragments win on scalar conflicts); each is
    checked against its digest sidecar first."""
    merged: dict = {}
    for path in paths:
        verify_file(path)
        try:
            with open(path) as fh:
                fragment = json.load(fh)
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(path, f"not a readable JSON metrics fragment ({exc})") from None
        if not isinstance(fragment, dict):
            raise InputError(path, "a metrics fragment must be a JSON object")
        merged = deep_merge(merged, fragment)
    return merged
