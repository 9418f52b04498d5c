"""Config validation: the shipped config is valid, and bad values are named by their key."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from landmarkdb.config import ConfigError, validate_config
from landmarkdb.render.presets import preset_problems

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


def test_shipped_config_is_valid(config):
    validate_config(config, SCHEMA, checks=[preset_problems])


@pytest.mark.parametrize("path,value,needle", [
    (("render", "presets", "room", "grid", "spacing"), -0.25, "render.presets.room.grid.spacing"),
    (("render", "presets", "room-tiny", "camera", "width"), "wide", "render.presets.room-tiny.camera.width"),
    (("features", "chunks"), 0, "features.chunks"),
    (("features", "sift", "contrast_threshold"), -1.0, "features.sift.contrast_threshold"),
    (("features", "sift", "nfeatures"), 1.5, "features.sift.nfeatures"),
    (("render", "presets", "room", "obstacles"), [[1.0, 1.0, 2.0]], "render.presets.room.obstacles.0"),
])
def test_bad_value_names_its_key(config, path, value, needle):
    bad = copy.deepcopy(config)
    node = bad
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    with pytest.raises(ConfigError, match=needle.replace(".", r"\.")):
        validate_config(bad, SCHEMA)


def test_unknown_key_is_rejected(config):
    bad = copy.deepcopy(config)
    bad["features"]["sift"]["contrast"] = 0.04
    with pytest.raises(ConfigError, match=r"features\.sift.*'contrast' was unexpected"):
        validate_config(bad, SCHEMA)


def test_preset_geometry_is_checked(config):
    bad = copy.deepcopy(config)
    bad["render"]["presets"]["room"]["grid"]["origin"] = [-1.0, 1.6]
    bad["render"]["presets"]["room"]["obstacles"].append([3.0, 2.0, 3.5, 2.5, 1.0])
    with pytest.raises(ConfigError) as info:
        validate_config(bad, SCHEMA, checks=[preset_problems])
    msg = str(info.value)
    assert "render.presets.room.grid: poses span" in msg
    assert "render.presets.room.obstacles[2]: box overlaps the pose grid" in msg
