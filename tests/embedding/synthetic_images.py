"""Synthetic camera frames: two "robots" seen from above as a shape moving along one path per
condition, the source a red disc, the target a green square (different colour and shape, the
same motion), on a dark floor. Frames are uint8 [H, W, 3]; ProxyData holds them flattened."""

from __future__ import annotations

import numpy as np

from common.embedding import ProxyData, TrajKey

FLOOR = (40, 40, 48)


def blob_frame(x: float, y: float, height: int, width: int, color: tuple[int, int, int],
               square: bool, radius: float = 0.12) -> np.ndarray:
    """A frame with a shape centred at (x, y) in image units ((−0.5, 0.5); x the column, y the
    row), of half-size `radius` (a share of the image's size)."""
    cols = (np.arange(width) + 0.5) / width - 0.5
    rows = (np.arange(height) + 0.5) / height - 0.5
    dx, dy = np.abs(cols[None, :] - x), np.abs(rows[:, None] - y)
    inside = np.maximum(dx, dy) <= radius if square else dx ** 2 + dy ** 2 <= radius ** 2
    frame = np.empty((height, width, 3), dtype=np.uint8)
    frame[:] = FLOOR
    frame[inside] = color
    return frame


def path(condition: int, T: int) -> np.ndarray:
    """Positions [T, 2] (x, y) of one condition: from near the centre towards one of four
    directions, along a slight curve."""
    tau = np.linspace(0.0, 1.0, T)
    ang = 0.5 + np.pi / 2 * condition + 0.6 * tau
    r = 0.05 + 0.25 * tau
    return np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1)


def blob_data(height: int = 12, width: int = 12, conditions=(0, 1, 2, 3), samples: int = 1,
              T: int = 10, noise: float = 0.0, seed: int = 0
              ) -> tuple[ProxyData, dict[TrajKey, np.ndarray]]:
    """ProxyData of frames (source red disc, target green square, time-paired motions) and the
    positions [T, 2] of each trajectory, keyed like the data. `noise` jitters the positions
    (image units) independently per robot."""
    rng = np.random.default_rng(seed)
    src, tgt, pos = {}, {}, {}
    for c in conditions:
        for s in range(samples):
            key = TrajKey("reach", c, s)
            p = path(c, T) + noise * rng.normal(size=(T, 2))
            q = p + noise * rng.normal(size=(T, 2))
            src[key] = np.stack([blob_frame(*xy, height, width, (230, 40, 40), False).ravel()
                                 for xy in p]).astype(np.float64)
            tgt[key] = np.stack([blob_frame(*xy, height, width, (40, 220, 60), True).ravel()
                                 for xy in q]).astype(np.float64)
            pos[key] = p
    return ProxyData(src, tgt, "disc", "square"), pos
