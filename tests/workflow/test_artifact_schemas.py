"""Every Parquet artifact of a default run has the columns and types of its one declared schema.

The schemas live next to the code that writes each artifact; a new artifact without a declared
schema, or a writer that drifts from its schema, fails here.
"""

from __future__ import annotations

from fnmatch import fnmatch

import pyarrow as pa
import pyarrow.parquet as pq

from landmarkdb.classes.tables import CLASSES_SCHEMA, VISIBILITY_SCHEMA
from landmarkdb.features import FEATURES_SCHEMA
from landmarkdb.filtering import FILTER_STATS_SCHEMA
from landmarkdb.landmarks import LANDMARKS_SCHEMA, OBSERVATIONS_SCHEMA
from landmarkdb.localize.points import POINTS_SCHEMA
from landmarkdb.localize.tables import ESTIMATES_SCHEMA
from landmarkdb.poses.tables import PAIRS_SCHEMA, POSES_SCHEMA
from landmarkdb.regions import REGIONS_SCHEMA, VIEW_REGIONS_SCHEMA
from landmarkdb.render.capture import CAMERAS_SCHEMA
from landmarkdb.tracking.tables import TRACK_SCHEMA

DATA = "data/room-tiny"
ARTIFACTS = [  # (path pattern under data/<dataset>/, schema); the first match applies
    ("features.parquet", FEATURES_SCHEMA),
    ("queries/features.parquet", FEATURES_SCHEMA),
    ("tracking/features/*.parquet", FEATURES_SCHEMA),
    ("classes.parquet", CLASSES_SCHEMA),
    ("visibility.parquet", VISIBILITY_SCHEMA),
    ("visibility_filtered.parquet", VISIBILITY_SCHEMA),
    ("filter_stats.parquet", FILTER_STATS_SCHEMA),
    ("pairs.parquet", PAIRS_SCHEMA),
    ("poses.parquet", POSES_SCHEMA),
    ("poses/*.parquet", POSES_SCHEMA),
    ("gt/cameras.parquet", CAMERAS_SCHEMA),
    ("queries/gt/cameras.parquet", CAMERAS_SCHEMA),
    ("trajectories/*/gt/cameras.parquet", CAMERAS_SCHEMA),
    ("regions/*_views.parquet", VIEW_REGIONS_SCHEMA),
    ("regions/*.parquet", REGIONS_SCHEMA),
    ("landmarks/*.parquet", LANDMARKS_SCHEMA),
    ("points.parquet", POINTS_SCHEMA),
    ("localization/members.parquet", OBSERVATIONS_SCHEMA),
    ("localization/*.parquet", ESTIMATES_SCHEMA),
    ("tracking/*.parquet", TRACK_SCHEMA),
]


def same_type(a: pa.DataType, b: pa.DataType) -> bool:
    """Equal types, list element names aside (Parquet stores them as "element")."""
    if pa.types.is_fixed_size_list(a) and pa.types.is_fixed_size_list(b):
        return a.list_size == b.list_size and same_type(a.value_type, b.value_type)
    if pa.types.is_list(a) and pa.types.is_list(b):
        return same_type(a.value_type, b.value_type)
    return a == b


def test_every_artifact_matches_its_declared_schema(tiny_run):
    root = tiny_run / DATA
    files = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.parquet"))
    assert "pairs.parquet" in files and "filter_stats.parquet" in files and "poses.parquet" in files
    problems = []
    for rel in files:
        schema = next((s for pattern, s in ARTIFACTS if fnmatch(rel, pattern)), None)
        if schema is None:
            problems.append(f"{rel}: no declared schema")
            continue
        got = pq.read_schema(root / rel)
        if got.names != schema.names:
            problems.append(f"{rel}: columns {got.names}, declared {schema.names}")
        else:
            problems += [f"{rel}: {f.name} is {f.type}, declared {g.type}" for f, g in zip(got, schema)
                         if not same_type(f.type, g.type)]
    assert not problems, "\n".join(problems)
