"""The region-of-interest detector: where a signal tower stands in a camera image.

A linear SVM scores every HOG window of the scale pyramid (:mod:`robot_agent.vision.hog`), as
the thesis's dlib detector did; the best window above the model's threshold is the tower. With
several towers in view the best-scoring one wins, which in training is the nearest, clearest
tower (the machine the robot stands in front of).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from robot_agent.vision.hog import Box, Level, feature_pyramid
from robot_agent.vision.model import LightModel

__all__ = ["TowerDetection", "TowerDetector", "best_window"]

Image = npt.NDArray[np.uint8]


@dataclass(frozen=True, slots=True)
class TowerDetection:
    """A tower window in base-size image pixels and its SVM score (higher: surer)."""

    box: Box
    score: float


def best_window(
    levels: list[Level], weights: npt.NDArray[np.float32], bias: float
) -> TowerDetection:
    """The highest-scoring window over all levels (score -inf if no level has a window)."""
    best = TowerDetection(Box(0.0, 0.0, 0.0, 0.0), float("-inf"))
    for level in levels:
        scores = level.scores(weights, bias)
        if scores.size == 0:
            continue
        k = int(np.argmax(scores))
        row, col = divmod(k, scores.shape[1])
        s = float(scores[row, col])
        if s > best.score:
            best = TowerDetection(level.box(row, col), s)
    return best


class TowerDetector:
    """Finds the signal tower of the machine in front of the camera."""

    def __init__(self, model: LightModel) -> None:
        self._weights = model.svm_weights
        self._bias = model.svm_bias
        self.threshold = model.threshold

    def detect(self, image: Image) -> TowerDetection | None:
        """The tower window of a BGR image, or None when no window scores above threshold."""
        found = best_window(feature_pyramid(image), self._weights, self._bias)
        return found if found.score >= self.threshold else None
