"""Merging the stages' metrics fragments."""

import json

import pytest

from landmarkdb.errors import InputError
from landmarkdb.report.metrics import deep_merge, merge_fragments


def test_deep_merge_recurses_and_later_wins():
    a = {"classes": {"retained": 3, "excluded": {"asymmetric": 1}}, "x": 1}
    b = {"classes": {"purity": 0.99, "excluded": {"same_pose": 2}}, "x": 2}
    assert deep_merge(a, b) == {"classes": {"retained": 3, "purity": 0.99,
                                            "excluded": {"asymmetric": 1, "same_pose": 2}}, "x": 2}
    assert a["classes"]["excluded"] == {"asymmetric": 1}  # inputs untouched


def test_merge_fragments_names_bad_file(tmp_path):
    good, bad = tmp_path / "a.json", tmp_path / "b.json"
    good.write_text(json.dumps({"classes": {"retained": 1}}))
    bad.write_text("[1, 2]")
    assert merge_fragments([good]) == {"classes": {"retained": 1}}
    with pytest.raises(InputError, match="b.json"):
        merge_fragments([good, bad])
