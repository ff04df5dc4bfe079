"""Light recognition with the shipped model on held-out images rendered by the simulator.

The seeded bound of the acceptance (issue 10, point 4): at least 99 % of 700 images, 100 per
exploration pattern, with varied pose, distance, exposure and noise, right. The benchmark
(benchmarks/bench_light_signal.py) prints the same figures on other seeds.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from field_model import Pose2D, StationPoint, Team, approach_pose
from physics_sim import CameraShot, SimConfig, World
from physics_sim.frames import CameraFrame
from physics_sim.link import camera_image_message
from physics_sim.machines import Lamp as SimLamp
from physics_sim.machines import LampState as SimLampState
from robot_agent.vision import (
    EXPLORATION_CODES,
    LampState,
    LampStateFilter,
    LightClassifier,
    LightModel,
    ModelError,
)
from robot_agent.vision.model import DEFAULT_MODEL
from robot_agent.vision.patterns import Lamp, lamps_of
from tools.light_dataset import Envelope, render_empty, samples, sequence

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def classifier() -> LightClassifier:
    return LightClassifier()


def test_seven_hundred_held_out_images_are_at_least_99_percent_right(
    classifier: LightClassifier,
) -> None:
    shots = list(samples(7100, EXPLORATION_CODES, 100))
    assert len(shots) == 700
    right = [classifier.classify(s.image).code == s.code for s in shots]
    per_code = {
        c: sum(r for r, s in zip(right, shots, strict=True) if s.code == c)
        for c in EXPLORATION_CODES
    }
    assert sum(right) >= 693, per_code
    assert min(per_code.values()) >= 95, per_code


def test_probabilities_are_a_distribution_and_agree_with_the_code(
    classifier: LightClassifier,
) -> None:
    for s in samples(7200, EXPLORATION_CODES, 3):
        frame = classifier.classify(s.image)
        assert frame.tower is not None and frame.tower.box.iou(s.box) > 0.4
        assert abs(sum(frame.probabilities) - 1.0) < 1e-4
        pattern = frame.pattern_probabilities()
        assert len(pattern) == 7 and abs(sum(pattern) - 1.0) < 1e-4
        if frame.code == s.code:
            assert max(range(7), key=lambda i: pattern[i]) == s.code - 1
            for lamp in Lamp:
                assert (frame.lit_probability(lamp) > 0.5) == (lamp in lamps_of(s.code))


def test_few_towers_where_there_is_none(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(7300)
    false = sum(classifier.classify(render_empty(rng)).found for _ in range(50))
    assert false <= 5


def test_blinking_lamps_over_a_second_at_five_hertz(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(7400)
    env = Envelope(distractor_machine=0.0, distractor_robot=0.0)
    cases = [
        {Lamp.RED: LampState.OFF, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.BLINK},
        {Lamp.RED: LampState.BLINK, Lamp.YELLOW: LampState.OFF, Lamp.GREEN: LampState.OFF},
        {Lamp.RED: LampState.BLINK, Lamp.YELLOW: LampState.BLINK, Lamp.GREEN: LampState.OFF},
        {Lamp.RED: LampState.ON, Lamp.YELLOW: LampState.BLINK, Lamp.GREEN: LampState.OFF},
        {Lamp.RED: LampState.OFF, Lamp.YELLOW: LampState.ON, Lamp.GREEN: LampState.ON},
    ]
    for states in cases:
        sim = {SimLamp(int(lamp)): SimLampState(int(s)) for lamp, s in states.items()}
        times = [12.3 + k / 5.0 for k in range(6)]
        f = LampStateFilter()
        for t, shot in zip(times, sequence(rng, sim, times, env), strict=True):
            f.add(t, classifier.classify(shot.image))
        assert f.estimate().lamps == states


def test_encoded_images_as_the_link_carries_them(classifier: LightClassifier) -> None:
    shot = next(samples(7500, (6,), 1))
    ok, buf = cv2.imencode(".jpg", shot.image, [cv2.IMWRITE_JPEG_QUALITY, 85])
    assert ok and classifier.classify_encoded(buf.tobytes()).code == 6
    big = cv2.resize(shot.image, (320, 240), interpolation=cv2.INTER_LINEAR)
    assert classifier.classify(big).code == 6  # other 4:3 sizes are scaled to the model's
    with pytest.raises(ValueError):
        classifier.classify_encoded(b"not an image")


def test_the_model_is_small_and_checked_when_loaded(tmp_path: Path) -> None:
    assert DEFAULT_MODEL.stat().st_size < 300_000  # its load time is the benchmark's to measure
    LightModel.load()
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"junk")
    with pytest.raises(ModelError):
        LightModel.load(broken)
    with np.load(DEFAULT_MODEL) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["svm_weights"] = arrays["svm_weights"][:10]
    short = tmp_path / "short.npz"
    np.savez(short, **arrays)
    with pytest.raises(ModelError):
        LightModel.load(short)


def test_the_runtime_imports_no_other_process_package() -> None:
    code = (
        "import sys, robot_agent.vision as v; v.LightClassifier(); "
        "bad = [m for m in sys.modules if m.split('.')[0] in "
        "('physics_sim', 'refbox_emulator', 'teamserver', 'match_runner', 'tools')]; "
        "print(bad); sys.exit(1 if bad else 0)"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_model_file_is_package_data() -> None:
    text = (ROOT / "pyproject.toml").read_text()
    assert '"robot_agent.vision" = ["light_model.npz"]' in text


def test_images_from_the_simulated_world_through_the_link(classifier: LightClassifier) -> None:
    """The whole path a robot sees: World camera -> SimCameraImage (JPEG) -> classifier,
    standing where the explore plan stands (field_model.approach_pose)."""
    world = World(SimConfig())
    machine = Pose2D(1.5, 3.0, 0.7)
    world.place_machine("C-RS1", machine)
    world.set_lamps("C-RS1", {SimLamp.RED: SimLampState.ON, SimLamp.GREEN: SimLampState.ON})
    views = [(StationPoint.CONVEYOR_INPUT, 0.4), (StationPoint.CONVEYOR_OUTPUT, 0.6)]
    for number, (point, back) in enumerate(views, start=1):
        rid = world.add_robot(Team.CYAN, number, pose=approach_pose(machine, point, 0.28, back))
        world.apply(rid, CameraShot(number))
    world.step()
    frames = [o for o in world.drain_outputs() if isinstance(o, CameraFrame)]
    assert len(frames) == 2
    for frame in frames:
        assert classifier.classify_encoded(camera_image_message(frame).data).code == 5
    # A third robot behind the first sees the tower hidden by it: no tower, not a wrong code.
    far = approach_pose(machine, StationPoint.CONVEYOR_INPUT, 0.28, 1.2)
    rid = world.add_robot(Team.CYAN, 3, pose=far)
    world.apply(rid, CameraShot(3))
    world.step()
    (hidden,) = [o for o in world.drain_outputs() if isinstance(o, CameraFrame)]
    assert not classifier.classify_encoded(camera_image_message(hidden).data).found


def test_any_image_gives_a_frame_and_odd_ones_no_tower(classifier: LightClassifier) -> None:
    rng = np.random.default_rng(7600)
    odd = [
        np.zeros((120, 160, 3), np.uint8),
        np.full((120, 160, 3), 255, np.uint8),
        rng.integers(0, 256, (120, 160, 3), dtype=np.uint8),
        rng.integers(0, 256, (6, 8, 3), dtype=np.uint8),
        rng.integers(0, 256, (480, 640, 3), dtype=np.uint8),
    ]
    for img in odd:
        frame = classifier.classify(img)
        assert not frame.found and frame.code is None
        assert frame.pattern_probabilities() == (0.0,) * 7
    with pytest.raises(ValueError):
        classifier.classify(np.zeros((120, 160), np.uint8))
