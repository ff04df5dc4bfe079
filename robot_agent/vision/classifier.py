"""Per-image light classification: tower window, then a small feed-forward network.

As in the thesis (section 6.3.3), the region of interest (here with a margin) is scaled to a
fixed size and its colour pixels, serialised, are the network's input; one logistic hidden
layer and a softmax give a probability for each of the eight lit/dark combinations of the
three lamps (the seven exploration patterns and "all dark", which single frames of blinking
lamps show).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

from robot_agent.vision.detector import TowerDetection, TowerDetector
from robot_agent.vision.hog import Box, normalise_image
from robot_agent.vision.model import CROP_MARGIN, PATCH_SIZE, LightModel, default_model
from robot_agent.vision.patterns import EXPLORATION_CODES, Lamp, lamps_of

__all__ = ["LightClassifier", "LightFrame", "patch_features"]

Image = npt.NDArray[np.uint8]
Floats = npt.NDArray[np.float32]
_LAMP_MASKS = {lamp: np.array([lamp in lamps_of(c) for c in range(8)]) for lamp in Lamp}


def patch_features(image: Image, box: Box) -> Floats:
    """The window and a margin around it (CROP_MARGIN of its size on each side, so that a
    window placed a cell or two off still holds all three lamps) scaled to PATCH_SIZE; BGR in
    [0, 1], serialised row by row. Beyond the image border the edge pixels repeat."""
    mx, my = CROP_MARGIN[0] * box.w, CROP_MARGIN[1] * box.h
    pad = round(max(box.w + 2 * mx, box.h + 2 * my)) + 1
    x0 = round(box.x - mx) + pad
    y0 = round(box.y - my) + pad
    x1 = max(round(box.x + box.w + mx) + pad, x0 + 1)
    y1 = max(round(box.y + box.h + my) + pad, y0 + 1)
    padded = cv2.copyMakeBorder(image, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    h, w = padded.shape[:2]
    crop = padded[min(max(y0, 0), h - 1) : min(y1, h), min(max(x0, 0), w - 1) : min(x1, w)]
    patch = cv2.resize(crop, PATCH_SIZE, interpolation=cv2.INTER_AREA)
    return np.asarray(patch, dtype=np.float32).reshape(-1) * np.float32(1.0 / 255.0)


@dataclass(frozen=True, slots=True)
class LightFrame:
    """What one image says about the tower in front: None/zeros when no tower was found."""

    tower: TowerDetection | None
    probabilities: tuple[float, ...]  # per lamp code 0..7 (sum 1), all 0.0 without a tower

    @property
    def found(self) -> bool:
        """Whether a tower was found."""
        return self.tower is not None

    @property
    def code(self) -> int | None:
        """The most probable lamp code, None without a tower."""
        if self.tower is None:
            return None
        return int(np.argmax(self.probabilities))

    def lit_probability(self, lamp: Lamp) -> float:
        """Probability that ``lamp`` is lit in this image (0.0 without a tower)."""
        return float(np.asarray(self.probabilities)[_LAMP_MASKS[lamp]].sum())

    def pattern_probabilities(self) -> tuple[float, ...]:
        """The thesis's result (Listing 6.31): seven probabilities for codes 1..7, renormalised
        over the lit patterns, or all zeros if no tower or no lit lamp was found."""
        p = np.asarray(self.probabilities, dtype=np.float64)[list(EXPLORATION_CODES)]
        total = float(p.sum())
        if self.tower is None or total <= 0.0 or self.code == 0:
            return (0.0,) * len(EXPLORATION_CODES)
        return tuple(float(x) for x in p / total)


class LightClassifier:
    """Image in, :class:`LightFrame` out. Loads the shipped model unless given one."""

    def __init__(self, model: LightModel | None = None) -> None:
        m = model if model is not None else default_model()
        self.detector = TowerDetector(m)
        self._mean = m.mean
        self._inv_scale = (1.0 / m.scale).astype(np.float32)
        self._w1, self._b1 = m.hidden_weights, m.hidden_bias
        self._w2, self._b2 = m.output_weights, m.output_bias

    def probabilities(self, features: Floats) -> Floats:
        """Softmax over the eight codes for patch features (n, d) or (d,)."""
        x = (np.atleast_2d(features) - self._mean) * self._inv_scale
        hidden = 1.0 / (1.0 + np.exp(-(x @ self._w1 + self._b1)))
        logits = hidden @ self._w2 + self._b2
        logits -= logits.max(axis=1, keepdims=True)
        e = np.exp(logits)
        out: Floats = (e / e.sum(axis=1, keepdims=True)).astype(np.float32)
        return out

    def classify(self, image: Image) -> LightFrame:
        """Find the tower in a BGR image (any size; 4:3 expected) and classify its lamps."""
        img = normalise_image(image)
        tower = self.detector.detect(img)
        if tower is None:
            return LightFrame(None, (0.0,) * 8)
        p = self.probabilities(patch_features(img, tower.box))[0]
        return LightFrame(tower, tuple(float(x) for x in p))

    def classify_encoded(self, data: bytes) -> LightFrame:
        """Classify a PNG or JPEG image as the simulator's SimCameraImage carries it."""
        image = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        if image is None:
            raise ValueError("camera image does not decode")
        return self.classify(np.asarray(image, dtype=np.uint8))
