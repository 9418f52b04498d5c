"""Procedural, photo-like textures rich in SIFT features, regenerated exactly from a scene.

Each surface gets a base material (paint, wood) and the scene's elements are drawn on top:
posters (gradients, shapes, text, multi-scale noise), tiled floor and ceiling patterns, rugs and
crate labels. A design is a pure function of (scene seed, design id, pixel size), so two elements
with the same design show identical pixels — the repeated posters and tiles that make ambiguous
features on purpose.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .scene import Element, Scene, Surface

_WORDS = ("EXIT", "LAB", "ROBOT", "VISION", "SIFT", "MAP", "ROOM", "NAVIGATION", "DANGER", "SAFETY",
          "CAMPUS", "LECTURE", "SEMINAR", "2009", "LANDMARK", "GRID", "POSE", "OFFICE", "CAUTION",
          "NO PARKING", "FIRE", "COFFEE", "QUIET", "CONFERENCE", "WELCOME", "LIBRARY", "MUSEUM")
_FONTS = (cv2.FONT_HERSHEY_SIMPLEX, cv2.FONT_HERSHEY_DUPLEX, cv2.FONT_HERSHEY_COMPLEX,
          cv2.FONT_HERSHEY_TRIPLEX, cv2.FONT_HERSHEY_PLAIN)


def _rng(scene_seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng([scene_seed, *key])


def fractal_noise(rng: np.random.Generator, h: int, w: int, cell: float, octaves: int = 5,
                  persistence: float = 0.55) -> np.ndarray:
    """Multi-scale value noise in [-1, 1]-ish: octaves of smooth random fields, finest last."""
    out = np.zeros((h, w), np.float32)
    amp, total = 1.0, 0.0
    for _ in range(octaves):
        gh, gw = max(2, int(math.ceil(h / cell)) + 1), max(2, int(math.ceil(w / cell)) + 1)
        grid = rng.standard_normal((gh, gw)).astype(np.float32)
        out += amp * cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)
        total += amp
        amp *= persistence
        cell = max(1.0, cell / 2)
    return out / total


def _colour(rng: np.random.Generator, lo: int = 20, hi: int = 235) -> tuple[int, int, int]:
    return tuple(int(c) for c in rng.integers(lo, hi, 3))


def _gradient(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    c0, c1 = np.array(_colour(rng), np.float32), np.array(_colour(rng), np.float32)
    ang = rng.uniform(0, 2 * np.pi)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    t = (xx * math.cos(ang) + yy * math.sin(ang))
    t = (t - t.min()) / max(1e-6, float(t.max() - t.min()))
    return c0 + t[..., None] * (c1 - c0)


def poster(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """A distinct poster: gradient, photo-like noise patch, shapes and text (uint8 BGR)."""
    img = _gradient(rng, h, w)
    img += 18 * fractal_noise(rng, h, w, cell=max(h, w) / 4)[..., None]
    s = min(h, w)
    # a "photograph": a patch of coloured multi-scale noise
    ph, pw = int(h * rng.uniform(0.3, 0.5)), int(w * rng.uniform(0.3, 0.5))
    y0, x0 = int(rng.integers(0, h - ph)), int(rng.integers(0, w - pw))
    photo = np.stack([fractal_noise(rng, ph, pw, cell=s / 10, octaves=6) for _ in range(3)], -1)
    img[y0:y0 + ph, x0:x0 + pw] = 128 + 90 * photo
    img = np.clip(img, 0, 255).astype(np.uint8)
    for _ in range(int(rng.integers(6, 12))):
        col = _colour(rng)
        kind = rng.integers(0, 4)
        cx, cy = int(rng.integers(0, w)), int(rng.integers(0, h))
        r = int(rng.uniform(0.04, 0.18) * s)
        thick = -1 if rng.random() < 0.6 else max(1, s // 80)
        if kind == 0:
            cv2.circle(img, (cx, cy), r, col, thick, cv2.LINE_AA)
        elif kind == 1:
            cv2.rectangle(img, (cx - r, cy - r // 2), (cx + r, cy + r), col, thick, cv2.LINE_AA)
        elif kind == 2:
            n = int(rng.integers(3, 7))
            ang = np.sort(rng.uniform(0, 2 * np.pi, n))
            rad = r * rng.uniform(0.5, 1.2, n)
            pts = np.c_[cx + rad * np.cos(ang), cy + rad * np.sin(ang)].astype(np.int32)
            cv2.fillPoly(img, [pts], col, cv2.LINE_AA)
        else:
            p2 = (int(rng.integers(0, w)), int(rng.integers(0, h)))
            cv2.line(img, (cx, cy), p2, col, max(1, s // 60), cv2.LINE_AA)
    for _ in range(int(rng.integers(2, 5))):
        text = " ".join(rng.choice(_WORDS, int(rng.integers(1, 3))))
        font = _FONTS[int(rng.integers(0, len(_FONTS)))]
        scale = rng.uniform(0.6, 1.6) * s / 400
        thick = max(1, int(round(scale * 2)))
        (tw, th), _ = cv2.getTextSize(text, font, scale, thick)
        org = (int(rng.integers(0, max(1, w - tw))), int(rng.integers(th, max(th + 1, h))))
        cv2.putText(img, text, org, font, scale, _colour(rng, 0, 255), thick, cv2.LINE_AA)
    frame = max(2, s // 60)
    cv2.rectangle(img, (0, 0), (w - 1, h - 1), _colour(rng, 10, 80), frame)
    return img


def floor_tile(rng: np.random.Generator, n: int) -> np.ndarray:
    """One square floor tile (n x n texels): veined stone with a grout border."""
    base = np.array(_colour(rng, 120, 200), np.float32)
    veins = np.abs(fractal_noise(rng, n, n, cell=n / 3, octaves=6))
    img = base - 70 * (veins < 0.08)[..., None] + 25 * fractal_noise(rng, n, n, cell=n / 8)[..., None]
    for _ in range(3):  # a few darker flecks and a motif, so the tile has corners and blobs
        c = (int(rng.integers(n // 5, 4 * n // 5)), int(rng.integers(n // 5, 4 * n // 5)))
        cv2.circle(img, c, int(n * rng.uniform(0.02, 0.06)), tuple(float(v) for v in base * 0.45), -1,
                   cv2.LINE_AA)
    g = max(2, n // 40)
    img[:g], img[-g:], img[:, :g], img[:, -g:] = 60, 60, 60, 60
    return np.clip(img, 0, 255).astype(np.uint8)


def ceiling_panel(rng: np.random.Generator, n: int) -> np.ndarray:
    """One acoustic ceiling panel (n x n texels): speckled with a metal frame."""
    speck = fractal_noise(rng, n, n, cell=max(2, n / 60), octaves=3)
    img = 215 + 14 * speck
    img = np.repeat(img[..., None], 3, -1)
    g = max(2, n // 50)
    img[:g], img[-g:], img[:, :g], img[:, -g:] = 150, 150, 150, 150
    return np.clip(img, 0, 255).astype(np.uint8)


def rug(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """A unique rug: bordered woven pattern with random medallions."""
    img = _gradient(rng, h, w) * 0.7
    img += 30 * fractal_noise(rng, h, w, cell=min(h, w) / 12, octaves=6)[..., None]
    img = np.clip(img, 0, 255).astype(np.uint8)
    b = max(4, min(h, w) // 12)
    cv2.rectangle(img, (b, b), (w - b, h - b), _colour(rng), max(2, b // 3), cv2.LINE_AA)
    for _ in range(int(rng.integers(5, 10))):
        c = (int(rng.integers(2 * b, w - 2 * b)), int(rng.integers(2 * b, h - 2 * b)))
        r = int(rng.uniform(0.03, 0.1) * min(h, w))
        cv2.circle(img, c, r, _colour(rng), -1, cv2.LINE_AA)
        cv2.circle(img, c, r // 2, _colour(rng), -1, cv2.LINE_AA)
    return img


def crate_label(rng: np.random.Generator, h: int, w: int) -> np.ndarray:
    """Stencilled label of a crate face: stripes, a number and a word."""
    img = np.full((h, w, 3), _colour(rng, 170, 240), np.uint8)
    col = _colour(rng, 0, 90)
    for k in range(int(rng.integers(2, 5))):
        y = int((k + 1) * h / 6)
        cv2.line(img, (0, y), (w, y + int(rng.integers(-h // 8, h // 8))), col, max(1, h // 30), cv2.LINE_AA)
    text = f"{rng.choice(_WORDS)} {int(rng.integers(10, 999))}"
    scale = 1.1 * w / 400
    cv2.putText(img, text, (w // 10, int(h * 0.75)), cv2.FONT_HERSHEY_DUPLEX, scale, col,
                max(1, int(scale * 2)), cv2.LINE_AA)
    return img


def _material(surface: Surface, h: int, w: int, rng: np.random.Generator, tpm: int) -> np.ndarray:
    """Base material of a surface: smooth paint or wood."""
    kind = surface.texture.get("kind", "paint")
    colour = np.array(surface.texture.get("colour", (200, 200, 200)), np.float32)
    if kind == "wood":
        grain = fractal_noise(rng, h, max(2, w // 8), cell=tpm / 25, octaves=4)
        grain = cv2.resize(grain, (w, h), interpolation=cv2.INTER_CUBIC)
        img = colour + 40 * grain[..., None] + 12 * fractal_noise(rng, h, w, cell=tpm / 10)[..., None]
    else:
        img = colour + 6 * fractal_noise(rng, h, w, cell=tpm / 2, octaves=3)[..., None]
    return np.clip(img, 0, 255).astype(np.uint8)


def _design(scene: Scene, element: Element, h: int, w: int) -> np.ndarray:
    rng = _rng(scene.seed, 1000 + element.design)
    tpm = scene.texels_per_m
    if element.kind == "poster":
        return poster(rng, h, w)
    if element.kind in ("floor_tiles", "ceiling_panels"):
        n = max(4, int(round(element.period * tpm)))
        tile = (floor_tile if element.kind == "floor_tiles" else ceiling_panel)(rng, n)
        reps = (h // n + 1, w // n + 1, 1)
        return np.tile(tile, reps)[:h, :w]
    if element.kind == "rug":
        return rug(rng, h, w)
    if element.kind == "crate_label":
        return crate_label(rng, h, w)
    raise ValueError(f"unknown element kind {element.kind!r}")


def surface_texture(scene: Scene, index: int) -> np.ndarray:
    """The full texture (uint8 BGR, rows from v_max down) of surface ``index``."""
    s = scene.surfaces[index]
    tpm = scene.texels_per_m
    w = max(2, int(round((s.u_range[1] - s.u_range[0]) * tpm)))
    h = max(2, int(round((s.v_range[1] - s.v_range[0]) * tpm)))
    img = _material(s, h, w, _rng(scene.seed, index), tpm)
    for e in scene.elements:
        if e.surface != index:
            continue
        if s.u_flip:
            c0 = int(round((s.u_range[1] - e.u_range[1]) * tpm))
            c1 = int(round((s.u_range[1] - e.u_range[0]) * tpm))
        else:
            c0 = int(round((e.u_range[0] - s.u_range[0]) * tpm))
            c1 = int(round((e.u_range[1] - s.u_range[0]) * tpm))
        r0 = int(round((s.v_range[1] - e.v_range[1]) * tpm))
        r1 = int(round((s.v_range[1] - e.v_range[0]) * tpm))
        c0, r0, c1, r1 = max(c0, 0), max(r0, 0), min(c1, w), min(r1, h)
        if c1 > c0 and r1 > r0:
            img[r0:r1, c0:c1] = _design(scene, e, r1 - r0, c1 - c0)
    return img


def all_textures(scene: Scene) -> list[np.ndarray]:
    return [surface_texture(scene, i) for i in range(len(scene.surfaces))]
