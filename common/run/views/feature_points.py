"""The image embedding's feature points drawn on the frames they came from (paper Fig. 5a):
one colour per point, the same on both robots' frames, so a point that means "the hand" sits on
each robot's hand. Numpy and PIL only.

A point is (x, y) in image units, (−0.5, 0.5) (:func:`common.embedding.maps.spatial_softmax`):
x is the column coordinate (−0.5 the left edge), y the row coordinate (−0.5 the top edge), so
the pixel column is (x + 0.5)·W and the row (y + 0.5)·H.
"""

from __future__ import annotations

import colorsys
from pathlib import Path

import numpy as np

GAP = 4
"""Pixels of background between the frames of a figure, after upscaling."""
BACKGROUND = (255, 255, 255)


def point_colours(k: int) -> np.ndarray:
    """K distinct saturated colours [K, 3] uint8 (evenly spaced hues), point k's colour."""
    return np.array([[round(255 * c) for c in colorsys.hsv_to_rgb(i / max(k, 1), 0.9, 1.0)]
                     for i in range(k)], dtype=np.uint8)


def mark_points(frames: np.ndarray, points: np.ndarray, scale: int = 4, radius: int = 2
                ) -> np.ndarray:
    """Frames ``[N, H, W, 3]`` uint8 upscaled ×`scale` (nearest) with their feature points
    ``[N, 2K]`` ((x_0, y_0, x_1, y_1, ...), see the module docstring) drawn as filled squares
    of half-size `radius` (upscaled pixels) in :func:`point_colours`, outlined in black;
    returns the frames side by side, ``[H·scale, N·(W·scale + GAP) − GAP, 3]`` uint8."""
    frames = np.asarray(frames, dtype=np.uint8)
    points = np.asarray(points, dtype=np.float64)
    n, height, width, _ = frames.shape
    if points.shape[0] != n or points.ndim != 2 or points.shape[1] % 2:
        raise ValueError(f"need points [N, 2K] for {n} frames, got {points.shape}")
    colours = point_colours(points.shape[1] // 2)
    big = frames.repeat(scale, axis=1).repeat(scale, axis=2)
    H, W = height * scale, width * scale
    for img, pts in zip(big, points.reshape(n, -1, 2), strict=True):
        for (x, y), colour in zip(pts, colours, strict=True):
            c = int(np.clip(np.floor((x + 0.5) * W), 0, W - 1))
            r = int(np.clip(np.floor((y + 0.5) * H), 0, H - 1))
            img[max(r - radius - 1, 0):r + radius + 2, max(c - radius - 1, 0):c + radius + 2] = 0
            img[max(r - radius, 0):r + radius + 1, max(c - radius, 0):c + radius + 1] = colour
    out = np.empty((H, n * (W + GAP) - GAP, 3), dtype=np.uint8)
    out[:] = BACKGROUND
    for i, img in enumerate(big):
        out[:, i * (W + GAP):i * (W + GAP) + W] = img
    return out


def feature_figure(source_frames: np.ndarray, source_points: np.ndarray,
                   target_frames: np.ndarray, target_points: np.ndarray, scale: int = 4
                   ) -> np.ndarray:
    """Two rows of :func:`mark_points`: the source's frames above, the target's below (as many
    frames per row, e.g. the same time steps of one condition), as one uint8 image."""
    top = mark_points(source_frames, source_points, scale)
    bottom = mark_points(target_frames, target_points, scale)
    if top.shape != bottom.shape:
        raise ValueError(f"the rows differ in size: {top.shape} vs {bottom.shape} (need as "
                         f"many frames of one size per robot)")
    gap = np.empty((GAP, top.shape[1], 3), dtype=np.uint8)
    gap[:] = BACKGROUND
    return np.concatenate([top, gap, bottom], axis=0)


def save_feature_figure(path: str | Path, source_frames: np.ndarray, source_points: np.ndarray,
                        target_frames: np.ndarray, target_points: np.ndarray, scale: int = 4
                        ) -> Path:
    """:func:`feature_figure` written as a PNG at `path`; returns the path."""
    from common.envs.render import save_png

    return save_png(feature_figure(source_frames, source_points, target_frames, target_points,
                                   scale), path)
