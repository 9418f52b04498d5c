"""Scene description of a rendered room: axis-aligned textured rectangles and labelled elements.

Every surface is a rectangle lying in a plane ``x[axis] == offset``; its texture coordinates are
metres along two in-plane axes (``u_axis``, ``v_axis``), with the texture's row 0 at ``v_max``.
*Elements* are labelled parts of a surface texture (a poster instance, the floor tiles, ...) so that
the ground truth can say which texture element a surface point lies on and whether that element
occurs more than once in the scene. The whole description is plain JSON; the texture pixels are
regenerated from it deterministically (see :mod:`landmarkdb.render.textures`).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError

AXES = "xyz"


@dataclass(frozen=True)
class Surface:
    """A textured rectangle in the plane x[axis] == offset, bounded in its two in-plane axes.

    normal_sign: the side the surface faces (+1 towards +axis, -1 towards -axis); used for shading.
    texture: the recipe of its texture: {"kind": ..., "seed": ..., ...} (see textures.py).
    """

    name: str
    axis: int
    offset: float
    u_axis: int
    v_axis: int
    u_range: tuple[float, float]
    v_range: tuple[float, float]
    normal_sign: int
    u_flip: bool = False  # texture columns run from u_max to u_min (so text reads left to right)
    texture: dict = field(default_factory=dict)

    @property
    def normal(self) -> np.ndarray:
        n = np.zeros(3)
        n[self.axis] = self.normal_sign
        return n


@dataclass(frozen=True)
class Element:
    """A labelled rectangle of one surface's texture (surface-plane metres)."""

    name: str
    kind: str  # "poster", "floor_tiles", "ceiling_panels", "rug", "crate_label", ...
    surface: int
    u_range: tuple[float, float]
    v_range: tuple[float, float]
    design: int  # identical designs => identical pixels; repeated when used by >1 element or tiled
    period: float = 0.0  # > 0: the design is a tile of this side (m) repeated over the element


@dataclass(frozen=True)
class Light:
    """A point light (position in metres, intensity as a fraction of full brightness at 1 m)."""

    position: tuple[float, float, float]
    intensity: float


@dataclass(frozen=True)
class Scene:
    surfaces: list[Surface]
    elements: list[Element]
    lights: list[Light]
    ambient: float
    texels_per_m: int
    size: tuple[float, float, float]
    seed: int

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=1, sort_keys=True)

    @classmethod
    def from_dict(cls, d: dict) -> Scene:
        return cls(
            surfaces=[Surface(**{**s, "u_range": tuple(s["u_range"]), "v_range": tuple(s["v_range"])})
                      for s in d["surfaces"]],
            elements=[Element(**{**e, "u_range": tuple(e["u_range"]), "v_range": tuple(e["v_range"])})
                      for e in d["elements"]],
            lights=[Light(tuple(li["position"]), li["intensity"]) for li in d["lights"]],
            ambient=d["ambient"],
            texels_per_m=d["texels_per_m"],
            size=tuple(d["size"]),
            seed=d["seed"],
        )

    def rect_array(self) -> np.ndarray:
        """(n_surfaces, 10) float64 for the kernels:
        axis, offset, u_axis, v_axis, u0, u1, v0, v1, normal_sign, u_flip."""
        return np.array([[s.axis, s.offset, s.u_axis, s.v_axis, *s.u_range, *s.v_range,
                          s.normal_sign, float(s.u_flip)] for s in self.surfaces],
                        dtype=np.float64).reshape(-1, 10)

    def repeated_designs(self) -> set[int]:
        """Designs that appear more than once: used by several elements, or tiled."""
        count: dict[int, int] = {}
        for e in self.elements:
            count[e.design] = count.get(e.design, 0) + (2 if e.period > 0 else 1)
        return {d for d, c in count.items() if c > 1}

    def texture_labels(self, surface: np.ndarray, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For surface points: the element index they lie on (-1: none) and whether it is repeated.

        A point on a repeated design (a poster shown twice, the tiled floor) is ambiguous by
        construction: the equivalence stage should exclude features found there.
        """
        surface = np.asarray(surface)
        points = np.asarray(points, dtype=np.float64)
        label = np.full(len(surface), -1, dtype=np.int32)
        repeated_designs = self.repeated_designs()
        repeated = np.zeros(len(surface), dtype=bool)
        # later elements are drawn on top of earlier ones, so they win
        for idx, e in enumerate(self.elements):
            s = self.surfaces[e.surface]
            u, v = points[:, s.u_axis], points[:, s.v_axis]
            inside = ((surface == e.surface) & (u >= e.u_range[0]) & (u <= e.u_range[1])
                      & (v >= e.v_range[0]) & (v <= e.v_range[1]))
            label[inside] = idx
            repeated[inside] = e.design in repeated_designs
        return label, repeated


def load_scene(path: str | os.PathLike) -> Scene:
    """Read a scene description written by the render stage (``gt/scene.json``)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "file not found")
    try:
        return Scene.from_dict(json.loads(p.read_text()))
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise InputError(p, f"not a valid scene description ({exc})") from None
