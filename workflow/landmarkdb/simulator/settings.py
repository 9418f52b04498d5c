"""Generator parameters of the four synthetic settings (thesis §8.2, SPEC §5.2), read from config.

A setting fixes the perimeter shape, the obstacles and one feature type. Shapes are either
axis-aligned rectangles (width and height sampled) or star-shaped polygons (side count and one
vertex radius per vertex sampled, vertex angles jittered around a regular spacing). The values
live in config.yaml under ``simulate.settings``; this module only turns them into typed records.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import InputError
from .distributions import Mixture, parse_mixture


@dataclass(frozen=True)
class RectangleShape:
    """An axis-aligned rectangle with sampled side lengths (m)."""

    width_m: Mixture
    height_m: Mixture


@dataclass(frozen=True)
class StarShape:
    """A star-shaped polygon around its centre.

    sides: vertex count; radius_m: distance of each vertex from the centre (sampled per vertex);
    angle_jitter: each vertex angle moves uniformly by up to ±angle_jitter/2 of the regular
    spacing 2π/sides (in [0, 1]; 1 keeps every angular gap below π, so the centre stays inside).
    """

    sides: Mixture
    radius_m: Mixture
    angle_jitter: float


Shape = RectangleShape | StarShape


@dataclass(frozen=True)
class ObstacleParams:
    """How many obstacles, their shape, and the free gap kept around each (m)."""

    count: Mixture
    shape: Shape
    clearance_m: float
    attempts: int


@dataclass(frozen=True)
class FeatureParams:
    """Feature density on all boundaries and the per-feature visibility distributions.

    per_metre: features per metre of boundary (perimeter and obstacles); the count of a world is
    round(per_metre * boundary length), positions uniform along the boundary.
    extent_deg: full opening of the visibility wedge, centred on the free-space edge normal.
    range_min_m, range_max_m: the visibility range [d_min, d_max].
    """

    per_metre: float
    extent_deg: Mixture
    range_min_m: Mixture
    range_max_m: Mixture


@dataclass(frozen=True)
class SettingParams:
    """Everything :func:`generate_world` needs for one synthetic setting.

    target_features_per_pose: the thesis's Table 8.4 value that ``features.per_metre`` is calibrated to.
    """

    name: str
    setting: int
    target_features_per_pose: float
    perimeter: Shape
    obstacles: ObstacleParams
    features: FeatureParams
    spacing_m: float
    connectivity: int


def _get(mapping: Any, key: str, source: str) -> Any:
    if not isinstance(mapping, Mapping):
        raise InputError(source, "must be a mapping")
    if key not in mapping:
        raise InputError(source, f"missing key '{key}'")
    return mapping[key]


def _number(mapping: Any, key: str, source: str, low: float, high: float = float("inf")) -> float:
    value = _get(mapping, key, source)
    if not isinstance(value, int | float) or isinstance(value, bool) or not low <= value <= high:
        raise InputError(f"{source}.{key}", f"must be a number in [{low}, {high}], got {value!r}")
    return float(value)


def _shape(spec: Any, source: str) -> Shape:
    if not isinstance(spec, Mapping) or len(spec) != 1 or next(iter(spec)) not in ("rectangle", "star"):
        raise InputError(source, "must be {rectangle: {...}} or {star: {...}}")
    kind, body = next(iter(spec.items()))
    where = f"{source}.{kind}"
    if kind == "rectangle":
        return RectangleShape(parse_mixture(_get(body, "width_m", where), f"{where}.width_m"),
                              parse_mixture(_get(body, "height_m", where), f"{where}.height_m"))
    return StarShape(parse_mixture(_get(body, "sides", where), f"{where}.sides"),
                     parse_mixture(_get(body, "radius_m", where), f"{where}.radius_m"),
                     _number(body, "angle_jitter", where, 0.0, 1.0))


def parse_setting(name: str, spec: Any, spacing_m: float, connectivity: int,
                  source: str = "config.yaml:simulate.settings") -> SettingParams:
    """One setting from its config mapping; a missing or bad value is an InputError naming its key."""
    where = f"{source}.{name}"
    obs, feat = _get(spec, "obstacles", where), _get(spec, "features", where)
    ow, fw = f"{where}.obstacles", f"{where}.features"
    return SettingParams(
        name=name,
        setting=int(_number(spec, "setting", where, 1, 99)),
        target_features_per_pose=_number(spec, "target_features_per_pose", where, 0.0),
        perimeter=_shape(_get(spec, "perimeter", where), f"{where}.perimeter"),
        obstacles=ObstacleParams(
            count=parse_mixture(_get(obs, "count", ow), f"{ow}.count"),
            shape=_shape(_get(obs, "shape", ow), f"{ow}.shape"),
            clearance_m=_number(obs, "clearance_m", ow, 0.0),
            attempts=int(_number(obs, "attempts", ow, 1, 100_000)),
        ),
        features=FeatureParams(
            per_metre=_number(feat, "per_metre", fw, 0.0),
            extent_deg=parse_mixture(_get(feat, "extent_deg", fw), f"{fw}.extent_deg"),
            range_min_m=parse_mixture(_get(feat, "range_min_m", fw), f"{fw}.range_min_m"),
            range_max_m=parse_mixture(_get(feat, "range_max_m", fw), f"{fw}.range_max_m"),
        ),
        spacing_m=spacing_m,
        connectivity=connectivity,
    )


def settings_from_config(simulate: Any, source: str = "config.yaml:simulate") -> dict[str, SettingParams]:
    """All settings of the ``simulate`` config section, keyed by name, with its spacing and connectivity."""
    spacing = _number(simulate, "spacing", source, 1e-3)
    connectivity = _get(simulate, "connectivity", source)
    if connectivity not in (4, 8):
        raise InputError(f"{source}.connectivity", f"must be 4 or 8, got {connectivity!r}")
    settings = _get(simulate, "settings", source)
    if not isinstance(settings, Mapping) or not settings:
        raise InputError(f"{source}.settings", "must be a non-empty mapping of named settings")
    return {name: parse_setting(name, spec, spacing, connectivity, f"{source}.settings")
            for name, spec in settings.items()}
