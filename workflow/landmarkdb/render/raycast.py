"""Exact ray-casting renderer of a scene of axis-aligned textured rectangles, and ground truth.

Every sample is a ray through the pinhole intersected with every surface plane; the nearest hit
inside its rectangle wins (depth test). Anti-aliasing: ``ss x ss`` stratified samples per pixel,
each shaded by a trilinear mip-mapped texture lookup sized to the sample's footprint on the surface,
and Lambertian light from the scene's point lights. :func:`raycast` maps pixels of an image with a
known pose to the 3-D surface points they see — the ground truth of every later stage.

Conventions: world x, y on the floor, z up; camera frame of OpenCV (x right, y down, z forward);
a pose is (R, t) of cam_from_world, X_cam = R @ X_world + t; pixel centres at integer coordinates.
"""

from __future__ import annotations

import math

import cv2
import numba
import numpy as np

from ..camera import Camera
from .scene import Scene

_NO_HIT = np.inf


class TexturePyramids:
    """All surfaces' mip-mapped textures packed into one flat buffer for the numba kernels."""

    def __init__(self, textures: list[np.ndarray], min_size: int = 4):
        levels_per = []
        for tex in textures:
            levels = [np.ascontiguousarray(tex, dtype=np.uint8)]
            while min(levels[-1].shape[:2]) >= 2 * min_size:
                levels.append(cv2.pyrDown(levels[-1]))
            levels_per.append(levels)
        n_levels = max(len(lv) for lv in levels_per)
        self.meta = np.zeros((len(textures), n_levels, 3), dtype=np.int64)  # offset, h, w
        chunks, offset = [], 0
        for s, levels in enumerate(levels_per):
            for li in range(n_levels):
                lv = levels[min(li, len(levels) - 1)]
                if li < len(levels):
                    chunks.append(lv.reshape(-1))
                    self.meta[s, li] = (offset, lv.shape[0], lv.shape[1])
                    offset += lv.size
                else:  # coarser than the coarsest level: reuse it
                    self.meta[s, li] = self.meta[s, len(levels) - 1]
        self.buffer = np.concatenate(chunks) if chunks else np.zeros(0, np.uint8)
        self.n_levels = np.array([len(lv) for lv in levels_per], dtype=np.int64)


@numba.njit(cache=True, inline="always")
def _nearest_hit(o, d, rects):
    """Index of the nearest surface hit by the ray o + t d (t > 0), and t; (-1, inf) if none."""
    best_t = _NO_HIT
    best_s = -1
    for s in range(rects.shape[0]):
        a = int(rects[s, 0])
        da = d[a]
        if da == 0.0:
            continue
        t = (rects[s, 1] - o[a]) / da
        if t <= 1e-9 or t >= best_t:
            continue
        ua = int(rects[s, 2])
        u = o[ua] + t * d[ua]
        if u < rects[s, 4] or u > rects[s, 5]:
            continue
        va = int(rects[s, 3])
        v = o[va] + t * d[va]
        if v < rects[s, 6] or v > rects[s, 7]:
            continue
        best_t = t
        best_s = s
    return best_s, best_t


@numba.njit(cache=True, inline="always")
def _ray(R, u, v, fx, fy, cx, cy, d):
    """World direction (z_cam = 1) of the ray through pixel coordinates (u, v), into d."""
    xc = (u - cx) / fx
    yc = (v - cy) / fy
    for i in range(3):
        d[i] = R[i, 0] * xc + R[i, 1] * yc + R[i, 2]


@numba.njit(cache=True, inline="always")
def _bilinear(buf, off, h, w, x, y, out):
    """Add the bilinear sample at texel (x, y) (clamped to the edge) of one level into out[0:3]."""
    if x < 0.0:
        x = 0.0
    if y < 0.0:
        y = 0.0
    if x > w - 1:
        x = w - 1.0
    if y > h - 1:
        y = h - 1.0
    x0 = int(x)
    y0 = int(y)
    x1 = min(x0 + 1, w - 1)
    y1 = min(y0 + 1, h - 1)
    fx = x - x0
    fy = y - y0
    for c in range(3):
        v00 = buf[off + (y0 * w + x0) * 3 + c]
        v01 = buf[off + (y0 * w + x1) * 3 + c]
        v10 = buf[off + (y1 * w + x0) * 3 + c]
        v11 = buf[off + (y1 * w + x1) * 3 + c]
        out[c] = ((v00 * (1 - fx) + v01 * fx) * (1 - fy) + (v10 * (1 - fx) + v11 * fx) * fy)


@numba.njit(cache=True, inline="always")
def _texel(s, p, rects, tpm):
    """Texture coordinates (level-0 texels) of point p on surface s."""
    ua = int(rects[s, 2])
    va = int(rects[s, 3])
    if rects[s, 9] > 0.5:
        x = (rects[s, 5] - p[ua]) * tpm - 0.5
    else:
        x = (p[ua] - rects[s, 4]) * tpm - 0.5
    y = (rects[s, 7] - p[va]) * tpm - 0.5
    return x, y


@numba.njit(cache=True, inline="always")
def _texture(s, x, y, level, buf, meta, n_levels, out, tmp):
    """Trilinear mip-mapped colour (BGR, 0..255 float) of surface s at texel (x, y) and mip
    ``level`` (>= 0), into out."""
    top = n_levels[s] - 1
    l0 = min(int(level), top)
    frac = level - l0 if l0 < top else 0.0
    l1 = min(l0 + 1, top)
    # cv2.pyrDown centres texel i of level l on texel 2^l i of level 0
    scale0 = 1.0 / (1 << l0)
    _bilinear(buf, meta[s, l0, 0], meta[s, l0, 1], meta[s, l0, 2], x * scale0, y * scale0, out)
    if frac > 0.0:
        scale1 = 1.0 / (1 << l1)
        _bilinear(buf, meta[s, l1, 0], meta[s, l1, 1], meta[s, l1, 2], x * scale1, y * scale1, tmp)
        for c in range(3):
            out[c] = out[c] * (1.0 - frac) + tmp[c] * frac


@numba.njit(cache=True, inline="always")
def _light(s, p, rects, lights, ambient):
    """Lambertian point lights with inverse-square fall-off, plus ambient light, at point p of
    surface s (a smooth function of p on the surface's plane)."""
    a = int(rects[s, 0])
    light = ambient
    for k in range(lights.shape[0]):
        lx = lights[k, 0] - p[0]
        ly = lights[k, 1] - p[1]
        lz = lights[k, 2] - p[2]
        d2 = lx * lx + ly * ly + lz * lz
        comp = (lights[k, a] - p[a]) * rects[s, 8]
        if comp > 0.0:
            light += lights[k, 3] * comp / (d2 * math.sqrt(d2))
    return light


@numba.njit(cache=True, inline="always")
def _shade(s, p, foot, rects, tpm, buf, meta, n_levels, lights, ambient, out, tmp):
    """Colour (BGR, 0..255 float) of surface s at point p, footprint ``foot`` texels, into out."""
    x, y = _texel(s, p, rects, tpm)
    level = math.log2(foot) if foot > 1.0 else 0.0
    _texture(s, x, y, level, buf, meta, n_levels, out, tmp)
    light = _light(s, p, rects, lights, ambient)
    for c in range(3):
        out[c] *= light


@numba.njit(cache=True, inline="always")
def _footprint(R, fx, fy, n, a, d, t, tpm):
    """Largest side (texels) of the surface patch seen by a 1/n-pixel step at the hit o + t d."""
    foot = 0.0
    for j in range(2):
        f = fx if j == 0 else fy
        k = R[a, j] / f / d[a]
        g2 = 0.0
        for i in range(3):
            g = t * (R[i, j] / f - d[i] * k) / n
            g2 += g * g
        g = math.sqrt(g2) * tpm
        if g > foot:
            foot = g
    return foot


@numba.njit(cache=True, parallel=True)
def _render_reference(R, C, fx, fy, cx, cy, width, height, ss, rects, tpm, buf, meta, n_levels,
                      lights, ambient):
    """The reference image that :func:`_render_tiles` reproduces: every pixel corner's ray is
    tested against every surface; a pixel whose four corner rays hit one surface is taken to lie
    wholly on it and is shaded once, with a mip level for its whole footprint; a pixel on a surface
    edge gets ss x ss samples, each with its own depth test."""
    corner = np.empty((height + 1, width + 1), np.int32)
    for r in numba.prange(height + 1):
        d = np.empty(3)
        for c in range(width + 1):
            _ray(R, c - 0.5, r - 0.5, fx, fy, cx, cy, d)
            corner[r, c] = _nearest_hit(C, d, rects)[0]
    img = np.zeros((height, width, 3), np.float32)
    for r in numba.prange(height):
        d = np.empty(3)
        p = np.empty(3)
        out = np.zeros(3)
        tmp = np.zeros(3)
        acc = np.zeros(3)
        for c in range(width):
            s0 = corner[r, c]
            n = 1
            if s0 != corner[r, c + 1] or s0 != corner[r + 1, c] or s0 != corner[r + 1, c + 1]:
                n = ss
            acc[0] = acc[1] = acc[2] = 0.0
            for sy in range(n):
                v = r + (sy + 0.5) / n - 0.5
                for sx in range(n):
                    _ray(R, c + (sx + 0.5) / n - 0.5, v, fx, fy, cx, cy, d)
                    if n == 1:  # the whole pixel lies on surface s0: intersect its plane only
                        s = s0
                        if s < 0:
                            continue
                        t = (rects[s, 1] - C[int(rects[s, 0])]) / d[int(rects[s, 0])]
                    else:
                        s, t = _nearest_hit(C, d, rects)
                        if s < 0:
                            continue
                    for i in range(3):
                        p[i] = C[i] + t * d[i]
                    foot = _footprint(R, fx, fy, n, int(rects[s, 0]), d, t, tpm)
                    _shade(s, p, foot, rects, tpm, buf, meta, n_levels, lights, ambient, out, tmp)
                    for ch in range(3):
                        acc[ch] += out[ch]
            for ch in range(3):
                img[r, c, ch] = acc[ch] / (n * n)
    return img


# Tiles of TILE x TILE pixels: a tile that only one surface's image overlaps is filled without
# depth tests, its mip level and light interpolated from its corners (both are smooth on a plane)
# when that is checked to be accurate; any other tile is rendered pixel by pixel as the reference.
TILE = 8
# Largest error allowed of the interpolated mip level (levels) and light (relative), checked at
# the tile centre: 0.005 level moves a trilinear blend by 0.5 %, 2e-4 light is 0.02 grey level at
# 100 (the sensor noise is 1 grey level).
_LEVEL_TOL = 0.005
_LIGHT_TOL = 2e-4


@numba.njit(cache=True, inline="always")
def _nearest_among(o, d, rects, cand, n_cand):
    """:func:`_nearest_hit` over the surfaces cand[:n_cand] (ascending, so ties break alike)."""
    best_t = _NO_HIT
    best_s = -1
    for k in range(n_cand):
        s = cand[k]
        a = int(rects[s, 0])
        da = d[a]
        if da == 0.0:
            continue
        t = (rects[s, 1] - o[a]) / da
        if t <= 1e-9 or t >= best_t:
            continue
        ua = int(rects[s, 2])
        u = o[ua] + t * d[ua]
        if u < rects[s, 4] or u > rects[s, 5]:
            continue
        va = int(rects[s, 3])
        v = o[va] + t * d[va]
        if v < rects[s, 6] or v > rects[s, 7]:
            continue
        best_t = t
        best_s = s
    return best_s, best_t


@numba.njit(cache=True, inline="always")
def _overlaps(poly, n_vert, x0, y0, x1, y1):
    """Whether the convex polygon poly[:n_vert] (image coordinates) meets the box [x0, x1] x
    [y0, y1]: the separating-axis test on the box's axes and the polygon's edges (a degenerate
    polygon, a surface seen edge-on, is tested by its bounding box only)."""
    if n_vert == 0:
        return False
    lo_x = hi_x = poly[0, 0]
    lo_y = hi_y = poly[0, 1]
    area = 0.0
    for k in range(n_vert):
        x, y = poly[k, 0], poly[k, 1]
        lo_x, hi_x, lo_y, hi_y = min(lo_x, x), max(hi_x, x), min(lo_y, y), max(hi_y, y)
        j = (k + 1) % n_vert
        area += x * poly[j, 1] - poly[j, 0] * y
    if hi_x < x0 or lo_x > x1 or hi_y < y0 or lo_y > y1:
        return False
    if abs(area) <= 1e-9 * max(1.0, (hi_x - lo_x) * (hi_y - lo_y)):
        return True
    sign = 1.0 if area > 0.0 else -1.0
    for k in range(n_vert):
        j = (k + 1) % n_vert
        ex = poly[j, 0] - poly[k, 0]
        ey = poly[j, 1] - poly[k, 1]
        outside = True  # all four box corners strictly right of a counter-clockwise edge
        for q in range(4):
            qx = x1 if q % 2 else x0
            qy = y1 if q // 2 else y0
            if sign * (ex * (qy - poly[k, 1]) - ey * (qx - poly[k, 0])) >= 0.0:
                outside = False
                break
        if outside:
            return False
    return True


@numba.njit(cache=True, inline="always")
def _level_light(R, C, fx, fy, cx, cy, s, u, v, rects, tpm, lights, ambient, d, p):
    """(ray parameter, unclamped mip level, light) of the ray through pixel (u, v) on the plane
    of surface s (extended beyond its rectangle)."""
    _ray(R, u, v, fx, fy, cx, cy, d)
    a = int(rects[s, 0])
    t = (rects[s, 1] - C[a]) / d[a]
    for i in range(3):
        p[i] = C[i] + t * d[i]
    foot = _footprint(R, fx, fy, 1, a, d, t, tpm)
    return t, math.log2(foot), _light(s, p, rects, lights, ambient)


@numba.njit(cache=True)
def _shade_pixel(R, C, fx, fy, cx, cy, r, c, n, s0, cand, n_cand, rects, tpm, buf, meta,
                 n_levels, lights, ambient, d, p, out, tmp, acc):
    """The reference's colour of pixel (r, c): one sample on surface s0 (n == 1) or n x n
    samples with their own depth tests among the candidates, into acc."""
    acc[0] = acc[1] = acc[2] = 0.0
    for sy in range(n):
        v = r + (sy + 0.5) / n - 0.5
        for sx in range(n):
            _ray(R, c + (sx + 0.5) / n - 0.5, v, fx, fy, cx, cy, d)
            if n == 1:
                s = s0
                if s < 0:
                    continue
                t = (rects[s, 1] - C[int(rects[s, 0])]) / d[int(rects[s, 0])]
            else:
                s, t = _nearest_among(C, d, rects, cand, n_cand)
                if s < 0:
                    continue
            for i in range(3):
                p[i] = C[i] + t * d[i]
            foot = _footprint(R, fx, fy, n, int(rects[s, 0]), d, t, tpm)
            _shade(s, p, foot, rects, tpm, buf, meta, n_levels, lights, ambient, out, tmp)
            for ch in range(3):
                acc[ch] += out[ch]
    for ch in range(3):
        acc[ch] /= n * n


@numba.njit(cache=True, parallel=True)
def _render_tiles(R, C, fx, fy, cx, cy, width, height, ss, rects, polys, n_verts, tpm, buf, meta,
                  n_levels, lights, ambient):
    """The reference's image, tile by tile (see TILE). A tile is *pure* when its four corner
    rays hit surface s and no other surface's image (``polys``: the projected rectangles clipped
    to the front of the camera, convex) meets it: then every ray in it hits s (the image of s is
    convex), every pixel is shaded once on s as in the reference, and only the texture
    coordinates are computed per pixel; the mip level and light come from bilinear interpolation
    of the tile's corners unless that misses the exact value at the tile centre by more than
    _LEVEL_TOL or _LIGHT_TOL. Any other tile tests its pixel corners against the surfaces whose
    images meet it."""
    n_s = rects.shape[0]
    n_tr = (height + TILE - 1) // TILE
    n_tc = (width + TILE - 1) // TILE
    grid = np.empty((n_tr + 1, n_tc + 1), np.int32)
    all_s = np.arange(n_s)
    for i in numba.prange(n_tr + 1):
        d = np.empty(3)
        for j in range(n_tc + 1):
            _ray(R, min(j * TILE, width) - 0.5, min(i * TILE, height) - 0.5, fx, fy, cx, cy, d)
            grid[i, j] = _nearest_among(C, d, rects, all_s, n_s)[0]
    img = np.zeros((height, width, 3), np.float32)
    for i in numba.prange(n_tr):
        d = np.empty(3)
        p = np.empty(3)
        out = np.zeros(3)
        tmp = np.zeros(3)
        acc = np.zeros(3)
        cand = np.empty(n_s, np.int64)
        corner = np.empty((TILE + 1, TILE + 1), np.int32)
        lv = np.empty(4)
        li = np.empty(4)
        r0 = i * TILE
        r1 = min(r0 + TILE, height)
        for j in range(n_tc):
            c0 = j * TILE
            c1 = min(c0 + TILE, width)
            n_cand = 0
            for s in range(n_s):
                if _overlaps(polys[s], n_verts[s], c0 - 1.0, r0 - 1.0, c1 + 0.0, r1 + 0.0):
                    cand[n_cand] = s
                    n_cand += 1
            s0 = grid[i, j]
            pure = (s0 == grid[i, j + 1] and s0 == grid[i + 1, j] and s0 == grid[i + 1, j + 1]
                    and ((n_cand == 0 and s0 < 0) or (n_cand == 1 and cand[0] == s0)))
            if pure and s0 < 0:
                continue  # nothing to see: black, as the reference
            if pure:
                smooth = True  # are the level and light bilinear enough over the tile?
                for k in range(4):
                    t, lv[k], li[k] = _level_light(R, C, fx, fy, cx, cy, s0, c0 + TILE * (k % 2),
                                                    r0 + TILE * (k // 2), rects, tpm, lights, ambient,
                                                    d, p)
                    smooth = smooth and t > 0.0
                if smooth:
                    t, lc, lic = _level_light(R, C, fx, fy, cx, cy, s0, c0 + TILE / 2, r0 + TILE / 2,
                                              rects, tpm, lights, ambient, d, p)
                    smooth = (abs(0.25 * (lv[0] + lv[1] + lv[2] + lv[3]) - lc) <= _LEVEL_TOL
                              and abs(0.25 * (li[0] + li[1] + li[2] + li[3]) - lic)
                              <= _LIGHT_TOL * lic)
                if smooth:
                    a = int(rects[s0, 0])
                    for r in range(r0, r1):
                        wy = (r - r0) / TILE
                        for c in range(c0, c1):
                            wx = (c - c0) / TILE
                            _ray(R, c, r, fx, fy, cx, cy, d)
                            t = (rects[s0, 1] - C[a]) / d[a]
                            for k in range(3):
                                p[k] = C[k] + t * d[k]
                            x, y = _texel(s0, p, rects, tpm)
                            w00 = (1.0 - wx) * (1.0 - wy)
                            w01 = wx * (1.0 - wy)
                            w10 = (1.0 - wx) * wy
                            w11 = wx * wy
                            level = w00 * lv[0] + w01 * lv[1] + w10 * lv[2] + w11 * lv[3]
                            light = w00 * li[0] + w01 * li[1] + w10 * li[2] + w11 * li[3]
                            _texture(s0, x, y, max(level, 0.0), buf, meta, n_levels, out, tmp)
                            for ch in range(3):
                                img[r, c, ch] = out[ch] * light
                    continue
                for r in range(r0, r1):
                    for c in range(c0, c1):
                        _shade_pixel(R, C, fx, fy, cx, cy, r, c, 1, s0, cand, n_cand, rects, tpm,
                                     buf, meta, n_levels, lights, ambient, d, p, out, tmp, acc)
                        for ch in range(3):
                            img[r, c, ch] = acc[ch]
                continue
            for a in range(r1 - r0 + 1):  # a mixed tile: the reference, among the candidates
                for b in range(c1 - c0 + 1):
                    _ray(R, c0 + b - 0.5, r0 + a - 0.5, fx, fy, cx, cy, d)
                    corner[a, b] = _nearest_among(C, d, rects, cand, n_cand)[0]
            for r in range(r0, r1):
                for c in range(c0, c1):
                    a, b = r - r0, c - c0
                    s = corner[a, b]
                    n = 1
                    if s != corner[a, b + 1] or s != corner[a + 1, b] or s != corner[a + 1, b + 1]:
                        n = ss
                    _shade_pixel(R, C, fx, fy, cx, cy, r, c, n, s, cand, n_cand, rects, tpm, buf,
                                 meta, n_levels, lights, ambient, d, p, out, tmp, acc)
                    for ch in range(3):
                        img[r, c, ch] = acc[ch]
    return img


def surface_images(rects: np.ndarray, camera: Camera, R_cw: np.ndarray, t_cw: np.ndarray,
                   near: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Each surface's image: its rectangle clipped to z_cam >= ``near`` and projected, a convex
    polygon of up to 5 vertices in pixel coordinates (polys (n, 5, 2), n_verts (n,); 0 vertices:
    wholly behind the camera). Every pixel whose ray hits the surface lies in it."""
    axis, u_axis, v_axis = rects[:, 0].astype(int), rects[:, 2].astype(int), rects[:, 3].astype(int)
    corners = np.zeros((len(rects), 4, 3))
    rows = np.arange(len(rects))
    for k, (u, v) in enumerate(((4, 6), (5, 6), (5, 7), (4, 7))):
        corners[rows, k, axis] = rects[:, 1]
        corners[rows, k, u_axis] = rects[:, u]
        corners[rows, k, v_axis] = rects[:, v]
    pc = corners @ np.asarray(R_cw, np.float64).T + np.asarray(t_cw, np.float64)
    polys = np.zeros((len(rects), 5, 2))
    n_verts = np.zeros(len(rects), np.int64)
    for s in range(len(rects)):
        kept = []  # Sutherland-Hodgman against the plane z = near
        for k in range(4):
            a, b = pc[s, k], pc[s, (k + 1) % 4]
            if a[2] >= near:
                kept.append(a)
            if (a[2] >= near) != (b[2] >= near):
                kept.append(a + (b - a) * (near - a[2]) / (b[2] - a[2]))
        for k, q in enumerate(kept):
            polys[s, k] = camera.fx * q[0] / q[2] + camera.cx, camera.fy * q[1] / q[2] + camera.cy
        n_verts[s] = len(kept)
    return polys, n_verts


@numba.njit(cache=True, parallel=True)
def _cast(R, C, uv, fx, fy, cx, cy, rects):
    n = uv.shape[0]
    surf = np.full(n, -1, np.int32)
    depth = np.full(n, np.inf)
    for i in numba.prange(n):
        d = np.empty(3)
        _ray(R, uv[i, 0], uv[i, 1], fx, fy, cx, cy, d)
        s, t = _nearest_hit(C, d, rects)
        surf[i] = s
        depth[i] = t
    return surf, depth


def _world_from_cam(R_cw: np.ndarray, t_cw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    R_wc = np.ascontiguousarray(np.asarray(R_cw, np.float64).T)
    return R_wc, -R_wc @ np.asarray(t_cw, np.float64)


def in_view(rects: np.ndarray, camera: Camera, R_cw: np.ndarray, t_cw: np.ndarray,
            margin_px: float = 2.0) -> np.ndarray:
    """Indices (ascending) of the surfaces that may be seen: those not wholly outside one plane
    of the view frustum (image plus ``margin_px``; a rectangle lies in the convex hull of its
    corners). No ray of the image can hit another surface, so :func:`render_image` tests only
    these, in the same order: the same nearest hit and tie-breaking, the same pixels."""
    axis, offset = rects[:, 0].astype(int), rects[:, 1]
    u_axis, v_axis = rects[:, 2].astype(int), rects[:, 3].astype(int)
    corners = np.zeros((len(rects), 4, 3))
    rows = np.arange(len(rects))
    for k, (u, v) in enumerate(((4, 6), (5, 6), (5, 7), (4, 7))):
        corners[rows, k, axis] = offset
        corners[rows, k, u_axis] = rects[:, u]
        corners[rows, k, v_axis] = rects[:, v]
    pc = corners @ np.asarray(R_cw, np.float64).T + np.asarray(t_cw, np.float64)
    x, y, z = pc[..., 0], pc[..., 1], pc[..., 2]
    lo_u = (-0.5 - margin_px - camera.cx) / camera.fx
    hi_u = (camera.width - 0.5 + margin_px - camera.cx) / camera.fx
    lo_v = (-0.5 - margin_px - camera.cy) / camera.fy
    hi_v = (camera.height - 0.5 + margin_px - camera.cy) / camera.fy
    outside = [z <= 0, x < lo_u * z, x > hi_u * z, y < lo_v * z, y > hi_v * z]
    return np.flatnonzero(~np.any([o.all(axis=1) for o in outside], axis=0))


def render_image(scene: Scene, pyramids: TexturePyramids, camera: Camera, R_cw: np.ndarray,
                 t_cw: np.ndarray, supersampling: int = 2) -> np.ndarray:
    """Linear-light render (float32 BGR, 0..255 before exposure) of the scene from pose (R, t);
    only the surfaces :func:`in_view` are intersected."""
    R_wc, C = _world_from_cam(R_cw, t_cw)
    lights = np.array([[*li.position, li.intensity] for li in scene.lights], np.float64).reshape(-1, 4)
    rects = scene.rect_array()
    seen = in_view(rects, camera, R_cw, t_cw)
    rects = np.ascontiguousarray(rects[seen])
    polys, n_verts = surface_images(rects, camera, R_cw, t_cw)
    return _render_tiles(R_wc, C, camera.fx, camera.fy, camera.cx, camera.cy, camera.width,
                         camera.height, int(supersampling), rects, polys, n_verts,
                         float(scene.texels_per_m), pyramids.buffer,
                         np.ascontiguousarray(pyramids.meta[seen]),
                         np.ascontiguousarray(pyramids.n_levels[seen]), lights, float(scene.ambient))


def raycast(scene: Scene, camera: Camera, R_cw: np.ndarray, t_cw: np.ndarray,
            uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """3-D surface points seen at pixels ``uv`` (N, 2) of an image taken from pose (R, t).

    Returns points (N, 3) in world metres (NaN where nothing is hit), the surface index (N,)
    (-1 for no hit) and the depth along the optical axis (N,) in metres.
    """
    uv = np.asarray(uv, np.float64).reshape(-1, 2)
    R_wc, C = _world_from_cam(R_cw, t_cw)
    surf, depth = _cast(R_wc, C, np.ascontiguousarray(uv), camera.fx, camera.fy, camera.cx, camera.cy,
                        scene.rect_array())
    dirs = np.c_[(uv[:, 0] - camera.cx) / camera.fx, (uv[:, 1] - camera.cy) / camera.fy]
    rays = np.c_[dirs, np.ones(len(dirs))] @ R_wc.T
    points = C + depth[:, None] * rays
    points[surf < 0] = np.nan
    return points, surf, np.where(surf < 0, np.nan, depth)


def project(camera: Camera, R_cw: np.ndarray, t_cw: np.ndarray, points: np.ndarray
            ) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (N, 2) and depth (N,) of world points; depth <= 0 means behind the camera."""
    pc = np.asarray(points, np.float64) @ np.asarray(R_cw, np.float64).T + np.asarray(t_cw, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = camera.project(pc)
    return uv, pc[:, 2]


def visible(scene: Scene, camera: Camera, R_cw: np.ndarray, t_cw: np.ndarray, points: np.ndarray,
            tol: float = 1e-6) -> np.ndarray:
    """Whether each world point is in the image and not occluded (ray-cast depth test)."""
    uv, z = project(camera, R_cw, t_cw, points)
    inside = (z > 0) & (uv[:, 0] >= -0.5) & (uv[:, 0] <= camera.width - 0.5) \
        & (uv[:, 1] >= -0.5) & (uv[:, 1] <= camera.height - 0.5)
    _, _, depth = raycast(scene, camera, R_cw, t_cw, np.where(inside[:, None], uv, 0.0))
    return inside & (depth >= z * (1 - tol) - tol)
