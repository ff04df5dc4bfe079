"""The trained light-signal model: one small ``.npz`` file shipped as package data.

It holds the tower detector (a linear SVM over the HOG window of :mod:`robot_agent.vision.hog`,
its bias and acceptance threshold), the lamp classifier (a feed-forward network with one
logistic hidden layer and a softmax over the eight lamp combinations, with its input
standardisation) and what it was trained with. Loading reads a few arrays (about a
millisecond); ``tools/train_light_model.py`` writes it.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from robot_agent.vision.hog import BINS, CELL_SIZES, FEATURE_DIM, WINDOW_CELLS

__all__ = [
    "CROP_MARGIN",
    "DEFAULT_MODEL",
    "PATCH_SIZE",
    "LightModel",
    "ModelError",
    "default_model",
]

Floats = npt.NDArray[np.float32]
DEFAULT_MODEL = Path(__file__).resolve().parent / "light_model.npz"
PATCH_SIZE = (12, 32)  # (width, height) of the cropped window as the classifier sees it
CROP_MARGIN = (0.25, 1.0 / 6.0)  # of the window's width and height, on each side: 1 and 2 cells
FORMAT = 2


class ModelError(Exception):
    """The model file is missing, damaged or made for other feature settings."""


def _geometry() -> dict[str, Any]:
    return {
        "format": FORMAT,
        "bins": BINS,
        "window_cells": list(WINDOW_CELLS),
        "cell_sizes": [round(c, 6) for c in CELL_SIZES],
        "patch_size": list(PATCH_SIZE),
        "crop_margin": [round(m, 6) for m in CROP_MARGIN],
    }


@dataclass(frozen=True, slots=True)
class LightModel:
    """Detector and classifier parameters (float32 arrays)."""

    svm_weights: Floats  # (FEATURE_DIM,)
    svm_bias: float
    threshold: float  # a window scoring below this is no tower
    mean: Floats  # (patch features,) input standardisation
    scale: Floats
    hidden_weights: Floats  # (patch features, hidden)
    hidden_bias: Floats
    output_weights: Floats  # (hidden, 8)
    output_bias: Floats
    info: dict[str, Any]  # training figures and settings, for reports

    def save(self, path: Path) -> None:
        """Write the model (compressed npz)."""
        meta = {"geometry": _geometry(), "info": self.info}
        np.savez_compressed(
            path,
            svm_weights=self.svm_weights,
            svm_bias=np.float32(self.svm_bias),
            threshold=np.float32(self.threshold),
            mean=self.mean,
            scale=self.scale,
            hidden_weights=self.hidden_weights,
            hidden_bias=self.hidden_bias,
            output_weights=self.output_weights,
            output_bias=self.output_bias,
            meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
        )

    @staticmethod
    def load(path: Path = DEFAULT_MODEL) -> LightModel:
        """Read a model; ModelError if it does not fit this code's feature settings."""
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except (OSError, ValueError) as e:
            raise ModelError(f"cannot read light model {path}: {e}") from e
        try:
            meta = json.loads(arrays["meta"].tobytes().decode())
            model = LightModel(
                svm_weights=arrays["svm_weights"].astype(np.float32),
                svm_bias=float(arrays["svm_bias"]),
                threshold=float(arrays["threshold"]),
                mean=arrays["mean"].astype(np.float32),
                scale=arrays["scale"].astype(np.float32),
                hidden_weights=arrays["hidden_weights"].astype(np.float32),
                hidden_bias=arrays["hidden_bias"].astype(np.float32),
                output_weights=arrays["output_weights"].astype(np.float32),
                output_bias=arrays["output_bias"].astype(np.float32),
                info=dict(meta.get("info", {})),
            )
        except (KeyError, ValueError, TypeError) as e:
            raise ModelError(f"light model {path} is incomplete: {e}") from e
        if meta.get("geometry") != _geometry():
            raise ModelError(f"light model {path} was trained with other feature settings")
        if model.svm_weights.shape != (FEATURE_DIM,):
            raise ModelError(f"light model {path}: detector weights of the wrong size")
        n_in = PATCH_SIZE[0] * PATCH_SIZE[1] * 3
        if model.hidden_weights.shape[0] != n_in or model.output_weights.shape[1] != 8:
            raise ModelError(f"light model {path}: classifier of the wrong shape")
        return model


@functools.lru_cache(maxsize=1)
def default_model() -> LightModel:
    """The shipped model, read once per process."""
    return LightModel.load(DEFAULT_MODEL)
