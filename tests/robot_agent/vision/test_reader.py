"""The light-reading skill core on images rendered by the simulator, with injected time."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from physics_sim.machines import Lamp as SimLamp
from physics_sim.machines import LampState as SimLampState
from robot_agent.vision import (
    CAMERA_RATE_HZ,
    Lamp,
    LampState,
    LightClassifier,
    LightReader,
    LightVerdict,
    ReadOutcome,
)
from tools.light_dataset import Envelope, render_empty, sequence

ENV = Envelope(distractor_machine=0.0, distractor_robot=0.0)


@pytest.fixture(scope="module")
def classifier() -> LightClassifier:
    return LightClassifier()


def read(
    reader: LightReader, frames: list[tuple[float, np.ndarray]], step: float
) -> LightVerdict | None:
    verdict = None
    for t, img in frames:
        data = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 85])[1].tobytes()
        reader.feed(t, data)
        verdict = reader.verdict(t + step / 2)
        if verdict is not None:
            break
    return verdict


def test_a_green_blink_is_read_in_about_a_second(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(8100)
    lamps = {SimLamp.RED: SimLampState.OFF, SimLamp.YELLOW: SimLampState.OFF}
    lamps[SimLamp.GREEN] = SimLampState.BLINK
    times = [40.0 + k / CAMERA_RATE_HZ for k in range(15)]
    shots = sequence(rng, lamps, times, ENV)
    reader = LightReader(classifier, now=40.0)
    verdict = read(reader, [(t, s.image) for t, s in zip(times, shots, strict=True)], 0.2)
    assert verdict is not None and verdict.outcome is ReadOutcome.DECIDED
    assert verdict.signal.lamps == {
        Lamp.RED: LampState.OFF,
        Lamp.YELLOW: LampState.OFF,
        Lamp.GREEN: LampState.BLINK,
    }
    assert verdict.ended - verdict.started <= 1.5 and verdict.images <= 8


def test_a_steady_pattern_gives_its_code(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(8200)
    lamps = {SimLamp.RED: SimLampState.ON, SimLamp.YELLOW: SimLampState.ON}
    lamps[SimLamp.GREEN] = SimLampState.OFF
    times = [7.0 + k / CAMERA_RATE_HZ for k in range(15)]
    shots = sequence(rng, lamps, times, ENV)
    verdict = read(
        LightReader(classifier, now=7.0),
        [(t, s.image) for t, s in zip(times, shots, strict=True)],
        0.2,
    )
    assert verdict is not None and verdict.signal.steady_code == 6
    probs = verdict.signal.pattern_probabilities
    assert max(range(7), key=lambda i: probs[i]) == 6 - 1


def test_images_at_the_blink_rate_end_undecided_at_the_timeout(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(8300)
    lamps = {SimLamp.RED: SimLampState.BLINK, SimLamp.YELLOW: SimLampState.OFF}
    lamps[SimLamp.GREEN] = SimLampState.OFF
    times = [3.0 + k * 0.5 for k in range(8)]  # 2 Hz: always the same phase
    shots = sequence(rng, lamps, times, ENV)
    verdict = read(
        LightReader(classifier, now=3.0, timeout=3.0),
        [(t, s.image) for t, s in zip(times, shots, strict=True)],
        0.5,
    )
    assert verdict is not None and verdict.outcome is ReadOutcome.UNDECIDED


def test_no_tower_in_view_ends_with_no_tower(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(8400)
    frames = [(k / 5.0, render_empty(rng)) for k in range(20)]
    verdict = read(LightReader(classifier, now=0.0, timeout=3.0), frames, 0.2)
    assert verdict is not None and verdict.outcome is ReadOutcome.NO_TOWER
    with pytest.raises(ValueError):
        LightReader(classifier, now=0.0).feed(0.1, b"garbage")
