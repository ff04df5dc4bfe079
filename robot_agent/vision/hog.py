"""Histograms of oriented gradients over a scale pyramid, for the signal-tower window detector.

OpenCV 5 dropped ``cv2.HOGDescriptor`` and ``cv2.ml`` from its main modules, so the descriptor of
Dalal and Triggs is computed here with cv2 filters and numpy: per-pixel gradients (the colour
channel of largest magnitude), 9 unsigned orientation bins with linear interpolation, cells,
2 x 2-cell blocks with L2-Hys normalisation, a window of ``WINDOW_CELLS`` cells. Each window
also carries the mean colour of its cells (BGR in [0, 1]): lit lamps are what is most
distinctive about a signal tower, and gradients alone do not see colour.

Scales: gradients are taken once, at the image's own resolution; the finest level pools them
into cells of ``CELL_SIZES[0]`` pixels and each coarser level pools the cells of the one before
(cv2.resize with INTER_AREA), so a level costs a small resize and some numpy, not a new
gradient pass (the "fast feature pyramid" idea of Dollar et al.).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

__all__ = [
    "BASE_SIZE",
    "BINS",
    "BLOCK_DIM",
    "COLOR_DIM",
    "FEATURE_DIM",
    "GRADIENT_DIM",
    "WINDOW_BLOCKS",
    "WINDOW_CELLS",
    "Box",
    "Level",
    "feature_pyramid",
    "normalise_image",
]

Image = npt.NDArray[np.uint8]
Floats = npt.NDArray[np.float32]

BASE_SIZE = (160, 120)  # (width, height) the model works on; other sizes are resized to it
BINS = 9
WINDOW_CELLS = (4, 12)  # (wide, tall): the lamp stack fills the middle 8 rows, 2 cells wide
WINDOW_BLOCKS = (WINDOW_CELLS[0] - 1, WINDOW_CELLS[1] - 1)
BLOCK_DIM = 4 * BINS
GRADIENT_DIM = WINDOW_BLOCKS[0] * WINDOW_BLOCKS[1] * BLOCK_DIM
COLOR_DIM = WINDOW_CELLS[0] * WINDOW_CELLS[1] * 3
FEATURE_DIM = GRADIENT_DIM + COLOR_DIM
# Cell sizes in pixels: window heights from 22 to 93 px of a 160 x 120 image, i.e. a tower
# from about 2.1 m down to 0.4 m in front of the default camera.
CELL_SIZES = tuple(1.8 * 1.2**k for k in range(8))


@dataclass(frozen=True, slots=True)
class Box:
    """An axis-aligned box in image pixels (x, y = top-left corner)."""

    x: float
    y: float
    w: float
    h: float

    def iou(self, other: Box) -> float:
        """Intersection over union with another box."""
        ix = max(0.0, min(self.x + self.w, other.x + other.w) - max(self.x, other.x))
        iy = max(0.0, min(self.y + self.h, other.y + other.h) - max(self.y, other.y))
        inter = ix * iy
        union = self.w * self.h + other.w * other.h - inter
        return inter / union if union > 0 else 0.0


@dataclass(frozen=True, slots=True)
class Level:
    """One pyramid level: normalised block features, cell colours and the cell size (in base
    pixels)."""

    blocks: Floats  # (blocks down, blocks across, BLOCK_DIM)
    colors: Floats  # (cells down, cells across, 3)
    cell: float

    @property
    def positions(self) -> tuple[int, int]:
        """Window positions (down, across) at this level."""
        by, bx = self.blocks.shape[:2]
        return max(0, by - WINDOW_BLOCKS[1] + 1), max(0, bx - WINDOW_BLOCKS[0] + 1)

    def box(self, row: int, col: int) -> Box:
        """The image box of the window whose top-left cell is (row, col)."""
        c = self.cell
        return Box(col * c, row * c, WINDOW_CELLS[0] * c, WINDOW_CELLS[1] * c)

    def window(self, row: int, col: int) -> Floats:
        """The descriptor (FEATURE_DIM,) of one window: gradient blocks, then cell colours."""
        wy, wx = WINDOW_BLOCKS[1], WINDOW_BLOCKS[0]
        cy, cx = WINDOW_CELLS[1], WINDOW_CELLS[0]
        grad = self.blocks[row : row + wy, col : col + wx].reshape(-1)
        color = self.colors[row : row + cy, col : col + cx].reshape(-1)
        return np.concatenate([grad, color])

    def scores(self, weights: Floats, bias: float) -> Floats:
        """Linear scores of every window position: (down, across)."""
        ny, nx = self.positions
        if ny == 0 or nx == 0:
            return np.empty((0, 0), dtype=np.float32)
        out = np.full((ny, nx), bias, dtype=np.float32)
        _correlate(out, self.blocks, weights[:GRADIENT_DIM], WINDOW_BLOCKS)
        _correlate(out, self.colors, weights[GRADIENT_DIM:], WINDOW_CELLS)
        return out


def _correlate(out: Floats, grid: Floats, weights: Floats, window: tuple[int, int]) -> None:
    """Add to ``out`` the dot product of every window of ``grid`` with ``weights``.

    The response of every grid cell to every slot of the window (one matrix product), then
    for each window the sum of its cells' responses to their slots: a strided view
    ``diag[y, x, i, j] = resp[y + i, x + j, i, j]`` summed in one pass."""
    ny, nx = out.shape
    wx, wy = window
    gy, gx, dim = grid.shape
    resp = (grid.reshape(-1, dim) @ weights.reshape(wy * wx, dim).T).reshape(gy, gx, wy, wx)
    s0, s1, s2, s3 = resp.strides
    diag = np.lib.stride_tricks.as_strided(
        resp, (ny, nx, wy, wx), (s0, s1, s0 + s2, s1 + s3), writeable=False
    )
    out += diag.sum(axis=(2, 3), dtype=np.float32)


def normalise_image(image: Image) -> Image:
    """The image at the model's size (BGR, uint8)."""
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError("expected a BGR image")
    if (image.shape[1], image.shape[0]) != BASE_SIZE:
        image = np.asarray(cv2.resize(image, BASE_SIZE, interpolation=cv2.INTER_AREA), np.uint8)
    return image


def _orientation_channels(image: Image) -> Floats:
    """Gradient magnitude split into BINS orientation channels (H, W, BINS)."""
    f = image.astype(np.float32)
    gx = cv2.Sobel(f, cv2.CV_32F, 1, 0, ksize=1)
    gy = cv2.Sobel(f, cv2.CV_32F, 0, 1, ksize=1)
    mag2 = gx * gx + gy * gy
    best = np.argmax(mag2, axis=2)[:, :, None]
    gx1 = np.take_along_axis(gx, best, axis=2)[:, :, 0]
    gy1 = np.take_along_axis(gy, best, axis=2)[:, :, 0]
    mag = np.sqrt(np.take_along_axis(mag2, best, axis=2)[:, :, 0])
    pos = (np.arctan2(gy1, gx1) % np.pi) * (BINS / np.pi) - 0.5  # unsigned orientation
    out = np.empty((*mag.shape, BINS), dtype=np.float32)
    for b in range(BINS):
        dist = np.abs(pos - b)
        dist = np.minimum(dist, BINS - dist)  # orientation wraps around
        out[:, :, b] = mag * np.maximum(0.0, 1.0 - dist)
    return out


def _pool(channels: Floats, size: tuple[int, int]) -> Floats:
    """Channels averaged down to ``size`` (width, height); cv2 resizes 3 channels at a time."""
    parts = [
        cv2.resize(channels[:, :, k : k + 3], size, interpolation=cv2.INTER_AREA)
        for k in range(0, BINS, 3)
    ]
    return np.concatenate(parts, axis=2).astype(np.float32)


def _blocks(cells: Floats) -> Floats:
    """2 x 2-cell blocks, L2-Hys normalised: (cells down - 1, cells across - 1, BLOCK_DIM)."""
    eps = np.float32(1e-3)
    # A block's squared norm is the sum of its four cells' (cheaper than over the blocks).
    sq = np.einsum("ijk,ijk->ij", cells, cells)
    block_sq = sq[:-1, :-1] + sq[:-1, 1:] + sq[1:, :-1] + sq[1:, 1:]
    v = np.concatenate([cells[:-1, :-1], cells[:-1, 1:], cells[1:, :-1], cells[1:, 1:]], axis=2)
    v *= (1.0 / np.sqrt(block_sq + eps))[:, :, None]
    np.minimum(v, np.float32(0.2), out=v)
    v *= (1.0 / np.sqrt(np.einsum("ijk,ijk->ij", v, v) + eps))[:, :, None]
    out: Floats = v.astype(np.float32, copy=False)
    return out


def feature_pyramid(image: Image) -> list[Level]:
    """Block features of a BGR image (any size; resized to BASE_SIZE) at every level."""
    img = normalise_image(image)
    cells = _orientation_channels(img)
    colors = img.astype(np.float32) * np.float32(1.0 / 255.0)
    width, height = BASE_SIZE
    levels = []
    for cell in CELL_SIZES:
        size = (round(width / cell), round(height / cell))
        if size[0] < WINDOW_CELLS[0] + 1 or size[1] < WINDOW_CELLS[1] + 1:
            break
        cells = _pool(cells, size)
        colors = np.asarray(cv2.resize(colors, size, interpolation=cv2.INTER_AREA), np.float32)
        # The cell size of the rounded grid, so that boxes match the pooled cells.
        levels.append(Level(_blocks(cells), colors, height / size[1]))
    return levels
