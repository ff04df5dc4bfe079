"""Per-robot camera stream settings, and the renderer made on first use.

Kept apart from :mod:`physics_sim.camera` so that a world whose robots never ask for images
never imports OpenCV.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from physics_sim.commands import CameraSettings
from physics_sim.config import CameraConfig

if TYPE_CHECKING:
    from physics_sim.camera import CameraRenderer


@dataclass(slots=True)
class CameraSettingsState:
    """What one robot's camera streams; ``rng`` is the robot's camera noise generator."""

    config: CameraConfig
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    _renderer: CameraRenderer | None = None

    @staticmethod
    def from_config(config: CameraConfig) -> CameraSettingsState:
        return CameraSettingsState(config)

    @property
    def enabled(self) -> bool:
        return self.config.enabled

    @property
    def rate_hz(self) -> float:
        return self.config.rate_hz

    @property
    def jpeg(self) -> bool:
        return self.config.jpeg

    @property
    def jpeg_quality(self) -> int:
        return self.config.jpeg_quality

    def update(self, cmd: CameraSettings) -> CameraSettingsState:
        """New settings; the renderer is kept unless the image size changed."""
        c = self.config
        width = int(cmd.width) if cmd.width else c.width
        height = int(cmd.height) if cmd.height else c.height
        if not (8 <= width <= 1280 and 8 <= height <= 960):
            width, height = c.width, c.height  # refuse absurd sizes, keep streaming
        rate = float(cmd.rate_hz) if cmd.rate_hz and cmd.rate_hz > 0 else c.rate_hz
        quality = c.jpeg_quality if cmd.jpeg_quality is None else int(cmd.jpeg_quality)
        new = replace(
            c,
            enabled=cmd.enabled,
            rate_hz=min(rate, 60.0),
            width=width,
            height=height,
            jpeg=c.jpeg if cmd.jpeg is None else cmd.jpeg,
            jpeg_quality=max(1, min(100, quality)),
        )
        keep = self._renderer if (width, height) == (c.width, c.height) else None
        state = CameraSettingsState(new, self.rng, keep)
        if keep is not None:
            keep.cfg = new
        return state

    def renderer(self) -> CameraRenderer:
        if self._renderer is None:
            from physics_sim.camera import CameraRenderer

            self._renderer = CameraRenderer(self.config, self.rng)
        return self._renderer
