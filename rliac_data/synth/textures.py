"""Procedural texture tiles of the ``lab`` look, and photographs from scikit-image.

Every tile is a float32 ``(S, S, 3)`` array of linear albedo in [0, 1]
(``S`` a power of two, :data:`TILE_SIZE`), seamless where it repeats (noise
is filtered with wrap-around), drawn from a numpy Generator: one tile per
material, so every instance has its own grain, weave, wear and stains.
Photographs (posters, screens, printed boxes) are the natural images that
scikit-image ships in ``skimage.data`` (no download), cropped to the face's
aspect ratio and converted from sRGB to linear.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np

#: Texture codes of the lab look (the plain look uses 0-5, rliac_data.synth.scene).
WOOD = 6
CARPET = 7
TILES = 8
PLASTER = 9
FABRIC = 10
METAL = 11
PLASTIC = 12
CARDBOARD = 13
FOLIAGE = 14
GLASS = 15
PHOTO = 16
PAPER = 17
SIGN = 18
PLATE = 19
RUG = 20
MARKING = 21
BOOKS = 22
KEYS = 23
WHITEBOARD = 24
#: Lowest code of this module.
FIRST_CODE = WOOD

#: Natural photographs shipped in the scikit-image wheel (``skimage.data``).
PHOTOS: tuple[str, ...] = (
    "astronaut",
    "coffee",
    "chelsea",
    "rocket",
    "hubble_deep_field",
    "immunohistochemistry",
    "retina",
    "camera",
    "coins",
    "moon",
    "clock",
    "colorwheel",
)
#: Scanned text pages (notices, sheets of paper).
TEXT_PAGES: tuple[str, ...] = ("text", "page")

#: Tile side (texels) per texture code.
TILE_SIZE: dict[int, int] = {
    WOOD: 128,
    CARPET: 128,
    TILES: 256,
    PLASTER: 128,
    FABRIC: 64,
    METAL: 64,
    PLASTIC: 32,
    CARDBOARD: 64,
    FOLIAGE: 64,
    GLASS: 128,
    PHOTO: 256,
    PAPER: 128,
    SIGN: 64,
    PLATE: 32,
    RUG: 128,
    MARKING: 64,
    BOOKS: 64,
    KEYS: 64,
    WHITEBOARD: 128,
}


def srgb_to_linear(rgb8: np.ndarray) -> np.ndarray:
    """Linear values in [0, 1] of 8-bit sRGB values."""
    x = np.asarray(rgb8, np.float32) / np.float32(255.0)
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4).astype(np.float32)


@functools.lru_cache(maxsize=32)
def sample_image(name: str) -> np.ndarray:
    """An image of ``skimage.data`` as HxWx3 uint8 RGB (grey images repeated, alpha dropped)."""
    from skimage import data

    img = np.asarray(getattr(data, name)())
    if img.dtype == bool:
        img = img.astype(np.uint8) * 255
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    return np.ascontiguousarray(img[..., :3].astype(np.uint8))


def photo_tile(name: str, aspect: float, size: int, crop: float = 1.0) -> np.ndarray:
    """The photograph ``name`` cropped to ``aspect`` (width / height of the face) and resized.

    ``crop`` < 1 zooms in (the central fraction of the largest crop); the tile
    is square, the face stretches it back to the photograph's proportions.
    """
    import cv2

    img = sample_image(name)
    h, w = img.shape[:2]
    if w / h > aspect:
        ch, cw = h, round(h * aspect)
    else:
        ch, cw = round(w / aspect), w
    ch, cw = max(1, round(ch * crop)), max(1, round(cw * crop))
    y0, x0 = (h - ch) // 2, (w - cw) // 2
    part = img[y0 : y0 + ch, x0 : x0 + cw]
    return srgb_to_linear(cv2.resize(part, (size, size), interpolation=cv2.INTER_AREA))


def _noise(rng: np.random.Generator, s: int, sigma: float | tuple[float, float]) -> np.ndarray:
    """Seamless Gaussian-filtered noise, zero mean, unit standard deviation (s x s)."""
    from scipy.ndimage import gaussian_filter

    n = gaussian_filter(rng.standard_normal((s, s)).astype(np.float32), sigma, mode="wrap")
    return ((n - n.mean()) / max(float(n.std()), 1e-9)).astype(np.float32)


def _blobs(rng: np.random.Generator, s: int, count: int, r: tuple[float, float]) -> np.ndarray:
    """Soft round blobs (0..1) at random places, wrapped around the tile edges."""
    yy, xx = np.mgrid[0:s, 0:s].astype(np.float32)
    out = np.zeros((s, s), np.float32)
    for _ in range(count):
        cy, cx = rng.uniform(0, s, 2)
        rad = float(rng.uniform(*r)) * s
        dy = np.minimum(np.abs(yy - cy), s - np.abs(yy - cy))
        dx = np.minimum(np.abs(xx - cx), s - np.abs(xx - cx))
        out = np.maximum(out, np.exp(-(dx**2 + dy**2) / (2 * rad**2)))
    return out


def _strokes(rng: np.random.Generator, s: int, count: int, length: float) -> np.ndarray:
    """Thin random strokes (0..1): scuffs and scratches."""
    import cv2

    canvas = np.zeros((s, s), np.float32)
    for _ in range(count):
        x0, y0 = rng.uniform(0, s, 2)
        ang = rng.uniform(0, np.pi)
        ln = rng.uniform(0.3, 1.0) * length * s
        x1, y1 = x0 + ln * np.cos(ang), y0 + ln * np.sin(ang)
        cv2.line(canvas, (int(x0), int(y0)), (int(x1), int(y1)), 1.0, 1, cv2.LINE_AA)
    return canvas


def _shade(color: np.ndarray, factor: np.ndarray) -> np.ndarray:
    return np.clip(color[None, None, :] * factor[..., None], 0.0, 1.0).astype(np.float32)


def wood(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Grain along the tile's u axis, warped rings, fine streaks and plank seams."""
    y = np.arange(s, dtype=np.float32)[:, None] / s
    warp = _noise(rng, s, (s / 10, s / 3))
    k = int(rng.integers(5, 12))
    rings = np.sin(2 * np.pi * (k * y + 0.05 * warp))
    streak = _noise(rng, s, (0.6, s / 10))
    f = 1.0 + 0.09 * rings + 0.06 * streak + 0.04 * _noise(rng, s, s / 6)
    planks = int(rng.choice([1, 2, 4]))
    rows = np.arange(s) % (s // planks)
    plank_gain = rng.uniform(0.88, 1.1, planks)[np.arange(s) // (s // planks)]
    f = f * plank_gain[:, None]
    f[rows < 1] *= 0.55
    return _shade(color, f)


def carpet(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Fibres, speckles of a second colour, worn paths and a few stains."""
    f = 1.0 + 0.13 * _noise(rng, s, 0.7) + 0.05 * _noise(rng, s, 3.0)
    f *= 1.0 + 0.08 * _noise(rng, s, s / 6)
    f *= 1.0 - 0.3 * _blobs(rng, s, int(rng.integers(0, 3)), (0.03, 0.08))
    tile = _shade(color, f)
    speck = rng.random((s, s)) < 0.06
    other = np.clip(color[::-1] * rng.uniform(0.6, 1.3), 0, 1)
    tile[speck] = other * f[speck, None]
    return tile


def tiles(color: np.ndarray, rng: np.random.Generator, s: int, per_side: int = 4) -> np.ndarray:
    """Square tiles with grout, a colour per tile, speckle, dirt and scuffs."""
    step = s // per_side
    idx = np.arange(s) // step
    jitter = rng.uniform(0.92, 1.08, (per_side, per_side, 1)) * rng.uniform(
        0.97, 1.03, (per_side, per_side, 3)
    )
    tile = color[None, None, :] * jitter[idx[:, None], idx[None, :]]
    f = 1.0 + 0.03 * _noise(rng, s, 0.8) - 0.06 * np.maximum(_noise(rng, s, s / 5), 0)
    f -= 0.35 * _strokes(rng, s, int(rng.integers(2, 8)), 0.12)
    f -= 0.25 * _blobs(rng, s, int(rng.integers(0, 3)), (0.02, 0.05))
    grout = (np.arange(s) % step) < 2
    f[grout, :] *= 0.62
    f[:, grout] *= 0.62
    return np.clip(tile * f[..., None], 0, 1).astype(np.float32)


def plaster(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Mottled paint with fine roughness and brownish stains."""
    f = 1.0 + 0.035 * _noise(rng, s, s / 10) + 0.02 * _noise(rng, s, 1.0)
    tile = _shade(color, f)
    stain = _blobs(rng, s, int(rng.integers(1, 4)), (0.03, 0.12))
    tint = np.array([0.8, 0.72, 0.55], np.float32)
    mix = (0.35 * stain)[..., None]
    return np.clip(tile * (1 - mix) + tile * tint * mix, 0, 1).astype(np.float32)


def fabric(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """A woven cloth, sometimes with stripes of a second colour."""
    i = np.arange(s)
    weave = 0.9 + 0.1 * (((i[:, None] // 2) + (i[None, :] // 2)) % 2)
    f = weave * (1.0 + 0.05 * _noise(rng, s, s / 8) + 0.04 * _noise(rng, s, 0.6))
    tile = _shade(color, f)
    if rng.random() < 0.35:
        band = (i // max(2, s // int(rng.integers(4, 9)))) % 2 == 1
        other = np.clip(color * rng.uniform(0.5, 0.8) + rng.uniform(0, 0.15, 3), 0, 1)
        tile[band, :] = other * f[band, :, None]
    return tile


def metal(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Brushed metal with scratches."""
    f = 1.0 + 0.06 * _noise(rng, s, (0.5, s / 4)) + 0.2 * _strokes(rng, s, 6, 0.3)
    return _shade(color, f)


def plastic(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Nearly uniform plastic with a faint mottle."""
    f = 1.0 + 0.025 * _noise(rng, s, 1.5) + 0.03 * _noise(rng, s, s / 6)
    return _shade(color, f)


def cardboard(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Fibrous cardboard with a band of tape and a printed label."""
    f = 1.0 + 0.06 * _noise(rng, s, (0.7, 5.0)) + 0.05 * _noise(rng, s, s / 8)
    tile = _shade(color, f)
    band = slice(int(0.44 * s), int(0.56 * s))
    tile[band] = np.clip(tile[band] * np.array([1.2, 1.15, 1.05], np.float32), 0, 1)
    y0, x0 = (int(v) for v in rng.integers(s // 8, s // 2, 2))
    tile[y0 : y0 + s // 6, x0 : x0 + s // 4] = 0.85
    tile[y0 + 2 : y0 + s // 6 - 2 : 3, x0 + 2 : x0 + s // 4 - 2] = 0.08
    return tile


def foliage(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Leaves of two greens with dark gaps."""
    n1, n2 = _noise(rng, s, 2.0), _noise(rng, s, 6.0)
    dark = np.array([0.1, 0.28, 0.08], np.float32)
    light = np.clip(color * 1.3, 0, 1)
    mix = np.clip(0.5 + 0.35 * n1, 0, 1)[..., None]
    tile = dark * (1 - mix) + light * mix
    gap = (n1 + 0.6 * n2) < -1.1
    tile[gap] *= 0.25
    return tile.astype(np.float32)


def glass(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """A window: bright sky, trees and buildings outside, dark frame and mullions."""
    y = np.arange(s, dtype=np.float32)[:, None] / s
    sky = np.broadcast_to(np.array([0.85, 0.93, 1.0], np.float32), (s, s, 3)).copy()
    sky *= (1.0 - 0.25 * y)[..., None]
    skyline = 0.62 + 0.1 * _noise(rng, s, (s, s / 14))[0]
    outside = y > skyline[None, :]
    sky[outside] = (
        np.array([0.35, 0.45, 0.32], np.float32) * (1 + 0.2 * _noise(rng, s, 2.0))[outside, None]
    )
    frame = np.zeros((s, s), bool)
    w = max(2, s // 32)
    frame[:w] = frame[-w:] = True
    frame[:, :w] = frame[:, -w:] = True
    frame[:, s // 2 - w // 2 : s // 2 + w // 2 + 1] = True
    sky[frame] = 0.06
    return np.clip(sky * color, 0, 1).astype(np.float32)


def paper(rng: np.random.Generator, s: int) -> np.ndarray:
    """A sheet of printed text (a crop of a scanned page)."""
    name = TEXT_PAGES[int(rng.integers(len(TEXT_PAGES)))]
    return np.clip(photo_tile(name, 0.75, s, float(rng.uniform(0.6, 1.0))) * 1.1 + 0.05, 0, 1)


def sign(rng: np.random.Generator, s: int) -> np.ndarray:
    """A safety sign: green exit, red fire, blue information; white pictogram."""
    import cv2

    bg = [(0.02, 0.45, 0.12), (0.75, 0.04, 0.03), (0.03, 0.15, 0.6)][int(rng.integers(3))]
    tile = np.broadcast_to(np.array(bg, np.float32), (s, s, 3)).copy()
    white = (0.92, 0.92, 0.9)
    kind = int(rng.integers(3))
    if kind == 0:  # an arrow
        pts = np.array([[0.15, 0.4], [0.6, 0.4], [0.6, 0.25], [0.88, 0.5], [0.6, 0.75]])
        pts = np.vstack([pts, [[0.6, 0.6], [0.15, 0.6]]])
        cv2.fillPoly(tile, [(pts * s).astype(np.int32)], white)
    elif kind == 1:  # a pictogram in a square
        cv2.rectangle(tile, (s // 5, s // 5), (4 * s // 5, 4 * s // 5), white, max(1, s // 16))
        cv2.circle(tile, (s // 2, s // 2), s // 8, white, -1)
    else:  # a letter-like bar and dot
        cv2.circle(tile, (s // 2, s // 4), s // 12, white, -1)
        cv2.rectangle(
            tile, (s // 2 - s // 14, s // 3 + 2), (s // 2 + s // 14, 4 * s // 5), white, -1
        )
    return srgb_to_linear(np.clip(tile * 255, 0, 255).astype(np.uint8))


def plate(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """A wall socket or switch plate with its holes."""
    import cv2

    tile = np.broadcast_to(color, (s, s, 3)).astype(np.float32).copy()
    cv2.rectangle(tile, (0, 0), (s - 1, s - 1), tuple(float(v) * 0.75 for v in color), 1)
    if rng.random() < 0.7:
        for cx in (s // 3, 2 * s // 3):
            cv2.circle(tile, (cx, s // 2), max(1, s // 12), (0.05, 0.05, 0.05), -1)
    else:
        cv2.rectangle(tile, (s // 3, s // 4), (2 * s // 3, 3 * s // 4), (0.7, 0.7, 0.68), -1)
    return tile


def rug(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """A patterned rug: border, diamonds or stripes, fibres."""
    i = np.arange(s, dtype=np.float32) / s
    other = np.clip(np.array(rng.uniform(0.05, 0.9, 3), np.float32), 0, 1)
    if rng.random() < 0.5:
        k = int(rng.integers(2, 5))
        d = np.abs(((i[:, None] * k) % 1) - 0.5) + np.abs(((i[None, :] * k) % 1) - 0.5)
        mask = d < 0.3
    else:
        mask = np.broadcast_to(((i * int(rng.integers(3, 9))) % 1 < 0.5)[None, :], (s, s))
    tile = np.where(mask[..., None], other, color).astype(np.float32)
    f = 1.0 + 0.12 * _noise(rng, s, 0.7)
    return np.clip(tile * f[..., None], 0, 1).astype(np.float32)


def marking(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Floor tape: plain or yellow and black hazard stripes, worn."""
    i = np.arange(s, dtype=np.float32) / s
    tile = np.broadcast_to(color, (s, s, 3)).astype(np.float32).copy()
    if rng.random() < 0.5:
        stripe = ((i[:, None] + i[None, :]) * 4) % 1 < 0.5
        tile[stripe] = 0.03
    wear = np.clip(_noise(rng, s, 3.0) - 1.2, 0, 1)
    return np.clip(tile * (1 - 0.5 * wear[..., None]) + 0.3 * wear[..., None], 0, 1).astype(
        np.float32
    )


def books(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """Book covers and spines: bands of colour with light title strips."""
    n = int(rng.integers(3, 7))
    cols = np.clip(rng.uniform(0.05, 0.9, (n, 3)) * 0.5 + color * 0.5, 0, 1).astype(np.float32)
    band = (np.arange(s) * n) // s
    tile = np.broadcast_to(cols[band][None, :, :], (s, s, 3)).copy()
    tile[s // 3 : s // 3 + max(1, s // 16)] = 0.85
    return tile


def keys(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """A keyboard: a grid of key caps on a dark base."""
    del rng
    tile = np.broadcast_to(color * 0.3, (s, s, 3)).astype(np.float32).copy()
    step = max(4, s // 8)
    i = np.arange(s) % step
    cap = (i >= 1) & (i < step - 1)
    tile[np.ix_(cap, cap)] = color
    return tile


def whiteboard(color: np.ndarray, rng: np.random.Generator, s: int) -> np.ndarray:
    """A whiteboard with a few marker strokes."""
    import cv2

    tile = np.broadcast_to(color, (s, s, 3)).astype(np.float32).copy()
    for _ in range(int(rng.integers(2, 6))):
        pts = rng.uniform(0.15, 0.85, (int(rng.integers(3, 7)), 2)) * s
        ink = [(0.05, 0.1, 0.6), (0.6, 0.05, 0.05), (0.05, 0.05, 0.05), (0.05, 0.4, 0.1)]
        cv2.polylines(tile, [pts.astype(np.int32)], False, ink[int(rng.integers(4))], 2)
    return tile


_MAKERS: dict[int, Callable[[np.ndarray, np.random.Generator, int], np.ndarray]] = {
    WOOD: wood,
    CARPET: carpet,
    TILES: tiles,
    PLASTER: plaster,
    FABRIC: fabric,
    METAL: metal,
    PLASTIC: plastic,
    CARDBOARD: cardboard,
    FOLIAGE: foliage,
    GLASS: glass,
    PLATE: plate,
    RUG: rug,
    MARKING: marking,
    BOOKS: books,
    KEYS: keys,
    WHITEBOARD: whiteboard,
}


def make_tile(
    code: int,
    color: tuple[float, float, float],
    rng: np.random.Generator,
    *,
    image: str = "",
    aspect: float = 1.0,
) -> np.ndarray:
    """The tile (S x S x 3 float32 linear albedo) of texture ``code``.

    Args:
        code: a code of this module.
        color: base albedo (linear RGB, 0..1); photographs are multiplied by it.
        rng: the tile's own generator (one per material: per-instance variation).
        image: ``skimage.data`` name for :data:`PHOTO`.
        aspect: width / height of the face a photograph covers.
    """
    s = TILE_SIZE[code]
    base = np.asarray(color, np.float32)
    if code == PHOTO:
        crop = float(rng.uniform(0.75, 1.0))
        return np.clip(photo_tile(image or PHOTOS[0], aspect, s, crop) * base, 0, 1)
    if code == PAPER:
        return paper(rng, s)
    if code == SIGN:
        return sign(rng, s)
    return np.ascontiguousarray(np.clip(_MAKERS[code](base, rng, s), 0.0, 1.0), dtype=np.float32)


__all__ = [
    "BOOKS",
    "CARDBOARD",
    "CARPET",
    "FABRIC",
    "FIRST_CODE",
    "FOLIAGE",
    "GLASS",
    "KEYS",
    "MARKING",
    "METAL",
    "PAPER",
    "PHOTO",
    "PHOTOS",
    "PLASTER",
    "PLASTIC",
    "PLATE",
    "RUG",
    "SIGN",
    "TEXT_PAGES",
    "TILES",
    "TILE_SIZE",
    "WHITEBOARD",
    "WOOD",
    "make_tile",
    "photo_tile",
    "sample_image",
    "srgb_to_linear",
]
