"""The rendered room preset: walls, floor, ceiling, box obstacles, posters and tiles.

``build_room(preset)`` turns a ``render.presets.<name>`` config section into a :class:`Scene`.
Posters are placed at random (seeded) on the walls without overlap; the first
``repeated_posters`` designs are placed twice (alternately on the same wall and on another wall),
and the floor and ceiling are tiled with one repeated design each, so the scene contains
ambiguous features on purpose.
"""

from __future__ import annotations

import numpy as np

from .scene import Element, Light, Scene, Surface

SLOT = 1.15  # width of one poster slot along a wall (m); posters are at most 1.05 m wide
_WALL_COLOURS = ((196, 206, 214), (180, 196, 200), (205, 200, 190), (190, 198, 186))


def _snap(x: float, tpm: int) -> float:
    return round(x * tpm) / tpm


def _vertical_face(name, axis, offset, normal_sign, u_axis, u_range, z_range, texture):
    """A vertical rectangle whose texture reads left to right for a viewer facing it."""
    n = np.zeros(2)
    n[axis] = normal_sign
    right = np.array([-n[1], n[0]])  # viewer looks along -n; right-hand side in the floor plane
    return Surface(name, axis, offset, u_axis, 2, tuple(u_range), tuple(z_range), normal_sign,
                   u_flip=bool(right[u_axis] < 0), texture=texture)


def _box_faces(idx: int, box: list[float], rng: np.random.Generator) -> list[Surface]:
    x0, y0, x1, y1, h = box
    wood = {"kind": "wood", "colour": [int(c) for c in rng.integers(70, 150, 3)]}
    return [
        _vertical_face(f"box{idx}_west", 0, x0, -1, 1, (y0, y1), (0.0, h), wood),
        _vertical_face(f"box{idx}_east", 0, x1, +1, 1, (y0, y1), (0.0, h), wood),
        _vertical_face(f"box{idx}_south", 1, y0, -1, 0, (x0, x1), (0.0, h), wood),
        _vertical_face(f"box{idx}_north", 1, y1, +1, 0, (x0, x1), (0.0, h), wood),
        Surface(f"box{idx}_top", 2, h, 0, 1, (x0, x1), (y0, y1), +1, texture=wood),
    ]


def wall_slots(length: float) -> int:
    """Number of poster slots on a wall of ``length`` metres (0.15 m kept free at each end)."""
    return int((length - 0.3) // SLOT)


def _place_posters(walls: list[int], surfaces: list[Surface], sizes: list[tuple[float, float]],
                   repeats: int, rng: np.random.Generator, tpm: int, height: float) -> list[Element]:
    """Posters spread evenly over the walls: every wall is cut into slots of SLOT metres, and the
    designs 0..P-1 (plus a second copy of designs 0..repeats-1, alternately on the same wall and
    on another wall) take random free slots; size and height vary within each slot."""
    slots = []
    for w in walls:
        s = surfaces[w]
        n = wall_slots(s.u_range[1] - s.u_range[0])
        start = s.u_range[0] + (s.u_range[1] - s.u_range[0] - n * SLOT) / 2
        slots += [(w, start + k * SLOT) for k in range(n)]
    jobs = [(d, "") for d in range(len(sizes))]
    jobs += [(d, "same" if d % 2 == 0 else "other") for d in range(min(repeats, len(sizes)))]
    if len(jobs) > len(slots):
        raise ValueError(f"{len(jobs)} posters do not fit into the {len(slots)} wall slots of "
                         f"{SLOT} m: use fewer posters or a larger room")
    free = [slots[i] for i in rng.permutation(len(slots))]
    home: dict[int, int] = {}
    elements = []
    for design, where in jobs:
        if where == "same":
            pick = next((k for k, (w, _) in enumerate(free) if w == home[design]), 0)
        elif where == "other":
            pick = next((k for k, (w, _) in enumerate(free) if w != home[design]), 0)
        else:
            pick = 0
        wall, u_slot = free.pop(pick)
        home.setdefault(design, wall)
        w_m, h_m = sizes[design]
        u0 = _snap(u_slot + rng.uniform(0.05, SLOT - 0.05 - w_m), tpm)
        zc = rng.uniform(0.75, min(1.7, height - 0.2 - h_m / 2))
        z0 = _snap(max(0.3, zc - h_m / 2), tpm)
        elements.append(Element(f"poster{design}" + (f"_copy_{where}_wall" if where else ""), "poster",
                                wall, (u0, u0 + w_m), (z0, z0 + h_m), design))
    return elements


def build_room(preset: dict) -> Scene:
    """The scene of a ``render.presets`` entry (see config.yaml for the meaning of each key)."""
    X, Y, H = (float(v) for v in preset["room_size"])
    tex = preset["textures"]
    tpm = int(tex["texels_per_m"])
    rng = np.random.default_rng([int(preset["seed"]), 0])
    colours = rng.permutation(len(_WALL_COLOURS))
    paint = [{"kind": "paint", "colour": list(_WALL_COLOURS[c])} for c in colours]
    surfaces = [
        Surface("floor", 2, 0.0, 0, 1, (0.0, X), (0.0, Y), +1, texture={"kind": "paint"}),
        Surface("ceiling", 2, H, 0, 1, (0.0, X), (0.0, Y), -1, texture={"kind": "paint"}),
        _vertical_face("wall_west", 0, 0.0, +1, 1, (0.0, Y), (0.0, H), paint[0]),
        _vertical_face("wall_east", 0, X, -1, 1, (0.0, Y), (0.0, H), paint[1]),
        _vertical_face("wall_south", 1, 0.0, +1, 0, (0.0, X), (0.0, H), paint[2]),
        _vertical_face("wall_north", 1, Y, -1, 0, (0.0, X), (0.0, H), paint[3]),
    ]
    walls = [2, 3, 4, 5]
    for b, box in enumerate(preset["obstacles"]):
        surfaces += _box_faces(b, [float(v) for v in box], rng)

    n_posters = int(tex["posters"])
    sizes = [(_snap(rng.uniform(0.55, 1.05), tpm), _snap(rng.uniform(0.5, 1.0), tpm))
             for _ in range(n_posters)]
    elements = [
        Element("floor_tiles", "floor_tiles", 0, (0.0, X), (0.0, Y), 100, period=float(tex["floor_tile_m"])),
        Element("ceiling_panels", "ceiling_panels", 1, (0.0, X), (0.0, Y), 101,
                period=float(tex["floor_tile_m"])),
    ]
    rw, rh = _snap(min(1.8, 0.3 * X), tpm), _snap(min(1.2, 0.3 * Y), tpm)
    rx, ry = _snap(rng.uniform(0.1 * X, 0.9 * X - rw), tpm), _snap(rng.uniform(0.1 * Y, 0.9 * Y - rh), tpm)
    elements.append(Element("rug", "rug", 0, (rx, rx + rw), (ry, ry + rh), 102))
    elements += _place_posters(walls, surfaces, sizes, int(tex["repeated_posters"]), rng, tpm, H)
    for s_idx, s in enumerate(surfaces):  # one unique stencilled label per box face
        if s.name.startswith("box"):
            du, dv = s.u_range[1] - s.u_range[0], s.v_range[1] - s.v_range[0]
            lw, lh = _snap(0.6 * du, tpm), _snap(0.35 * dv, tpm)
            u0, v0 = _snap(s.u_range[0] + 0.2 * du, tpm), _snap(s.v_range[0] + 0.35 * dv, tpm)
            elements.append(Element(f"{s.name}_label", "crate_label", s_idx, (u0, u0 + lw), (v0, v0 + lh),
                                    200 + s_idx))
    lights = [Light((X * f, Y / 2, H - 0.05), 1.4) for f in (0.3, 0.7)]
    return Scene(surfaces, elements, lights, ambient=0.55, texels_per_m=tpm, size=(X, Y, H),
                 seed=int(preset["seed"]))
