"""The landmark database a tracking job names (config.yaml ``tracking.databases``).

* ``full``: every class with a 3-D point;
* ``<setting>`` (``<algorithm>_k<k>_e<eps>`` or a view-level ``..._views``): the region database
  of that decomposition setting, with its region structure (the region-switching tracker needs it);
* ``kcover_<setting>``, ``ilp_<setting>`` (and ``random_<setting>``): a same-size baseline, a flat
  database of exactly as many points as the setting's region database, chosen by the localize
  stage's K-cover or summarization ILP over the setting's nodes — so a tracking table tells whether
  the regions or just any that many landmarks do the work.

Every database is built by the localize stage (``database.named_database``,
``runs.same_size_classes``): tracking and single-image localization compare the same databases.
The regions' model views are used by no tracker, so no landmarks table is read.
"""

from __future__ import annotations

import re

import pyarrow as pa

from ..landmarks import LANDMARKS_SCHEMA
from ..localize import LandmarkDatabase, full_database, subset
from ..localize.database import named_database
from ..localize.runs import BASELINES, SETTING, same_size_classes

BASELINE = re.compile(rf"^({'|'.join(BASELINES)})_(.+)$")


def region_setting(name: str) -> str | None:
    """The region setting a database name depends on (its regions table), None for ``full``."""
    if name == "full":
        return None
    found = BASELINE.match(name)
    setting = found[2] if found else name
    if SETTING.search(setting) is None:
        raise ValueError(f"tracking database {name!r} is not full, a region setting "
                         f"<algorithm>_k<k>_e<eps>[_views] or <baseline>_<setting> ({', '.join(BASELINES)})")
    return setting


def tracking_database(name: str, points: pa.Table, members: pa.Table, descriptors: str, poses: pa.Table,
                      regions: pa.Table | None, seed: int, ilp_node_limit: int) -> LandmarkDatabase:
    """The database ``name`` (module doc) from points.parquet, the members table, the dataset's
    poses table and, unless ``full``, the setting's regions table; ``seed`` and ``ilp_node_limit``
    are the localize stage's (``random`` draws from it, the ILP stops at that node count)."""
    setting = region_setting(name)
    if setting is None:
        return full_database(points, members, descriptors=descriptors, name="full")
    region_db = named_database(setting, points, members, descriptors, poses, LANDMARKS_SCHEMA.empty_table(),
                               regions)
    found = BASELINE.match(name)
    if found is None:
        return region_db
    full = full_database(points, members, descriptors=descriptors, name="full")
    k = int(SETTING.search(setting)[1])
    chosen = same_size_classes(found[1], setting, k, members, full, region_db.n_points, seed, ilp_node_limit)
    return subset(full, chosen, name)
