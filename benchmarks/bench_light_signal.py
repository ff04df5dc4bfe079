"""Light-signal recognition on held-out images rendered by the simulator's camera.

    python benchmarks/bench_light_signal.py [--per-pattern 100] [--seed 20160700] [--model PATH]

Images: ``--per-pattern`` of each of the seven 2016 exploration patterns (steady lamps; 700 by
default) from seeds the training script never uses, drawn from tools.light_dataset's envelope:
robot 0.5-2.0 m in front of an input or output face, +-0.45 m lateral, +-0.3 rad heading
error, turning up to 0.8 rad/s, exposure spread 0.08-0.3, noise 1.5-9 grey levels, defocus,
JPEG 55-95 or PNG, a second machine or another robot in some images. Also: all-dark towers,
images without a tower, and blinking sequences through the ON/OFF/BLINK filter at 5 Hz.

Printed: accuracy overall and per pattern (target >= 99 %), the confusion of the errors, tower
detection rate, CPU time per image (process time, median and 95th percentile; one BLAS thread)
against the baseline of decoding the JPEG alone, model size and load time.
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # an agent shares two cores with others
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import statistics
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import cv2
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from physics_sim.machines import Lamp as SimLamp
from physics_sim.machines import LampState as SimLampState
from robot_agent.vision import (
    EXPLORATION_CODES,
    LampState,
    LampStateFilter,
    LightClassifier,
    LightModel,
    name_of,
)
from robot_agent.vision.model import DEFAULT_MODEL
from robot_agent.vision.patterns import Lamp
from tools.light_dataset import Envelope, render, render_empty, samples, sequence

cv2.setNumThreads(1)


def _pct(values: list[float], q: float) -> float:
    return sorted(values)[min(len(values) - 1, int(q * len(values)))]


def bench_patterns(clf: LightClassifier, seed: int, per: int) -> float:
    """Accuracy on the seven steady patterns; prints the figures, returns the accuracy."""
    shots = list(samples(seed, EXPLORATION_CODES, per))
    right: Counter[int] = Counter()
    errors: Counter[tuple[int, int | None]] = Counter()
    found = 0
    cpu: list[float] = []
    decode: list[float] = []
    for s in shots:
        data = cv2.imencode(".jpg", s.image, [cv2.IMWRITE_JPEG_QUALITY, 95])[1].tobytes()
        t0 = time.process_time()
        cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
        t1 = time.process_time()
        frame = clf.classify(s.image)
        t2 = time.process_time()
        decode.append(t1 - t0)
        cpu.append(t2 - t1)
        found += frame.found
        if frame.code == s.code:
            right[s.code] += 1
        else:
            errors[(s.code, frame.code)] += 1
    total = sum(right.values())
    acc = total / len(shots)
    print(f"steady patterns: {total}/{len(shots)} right = {100 * acc:.2f} % (target >= 99 %)")
    print(
        "  per pattern: " + ", ".join(f"{name_of(c)} {right[c]}/{per}" for c in EXPLORATION_CODES)
    )
    print(f"  tower found in {found}/{len(shots)} images")
    if errors:
        worst = ", ".join(
            f"{name_of(a)} as {name_of(b) if b is not None else 'no tower'} x{n}"
            for (a, b), n in errors.most_common(8)
        )
        print(f"  errors: {worst}")
    ms = [1000 * c for c in cpu]
    print(
        f"CPU per image: median {statistics.median(ms):.2f} ms, p95 {_pct(ms, 0.95):.2f} ms; "
        f"baseline JPEG decode alone {1000 * statistics.median(decode):.2f} ms "
        f"(ratio {statistics.median(cpu) / max(statistics.median(decode), 1e-9):.1f}x)"
    )
    return acc


def bench_dark_and_empty(clf: LightClassifier, seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    dark = [render(rng, 0) for _ in range(n)]
    right = sum(1 for s in dark if clf.classify(s.image).code == 0)
    empty = [render_empty(rng) for _ in range(n)]
    false = sum(1 for img in empty if clf.classify(img).found)
    print(f"all-dark towers: {right}/{n} right; images without a tower: {false}/{n} false towers")


def bench_blinking(clf: LightClassifier, seed: int, n: int, rate_hz: float = 5.0) -> None:
    """Random ON/OFF/BLINK lamp patterns, 1.2 s of frames at ``rate_hz`` from a still robot."""
    rng = np.random.default_rng(seed)
    env = Envelope(distractor_machine=0.0, distractor_robot=0.0)
    right = undecided = 0
    for _ in range(n):
        states = {lamp: LampState(int(rng.integers(0, 3))) for lamp in Lamp}
        sim = {SimLamp(int(lamp)): SimLampState(int(s)) for lamp, s in states.items()}
        start = float(rng.uniform(0.0, 100.0))
        times = [start + k / rate_hz for k in range(int(1.2 * rate_hz))]
        filt = LampStateFilter()
        for t, shot in zip(times, sequence(rng, sim, times, env), strict=True):
            filt.add(t, clf.classify(shot.image))
        est = filt.estimate()
        if not est.decided:
            undecided += 1
        elif est.lamps == states:
            right += 1
    print(
        f"ON/OFF/BLINK over 1.2 s at {rate_hz:g} Hz: {right}/{n} sequences right, "
        f"{undecided} undecided"
    )


_STARTUP = """
import time
t0 = time.process_time()
import numpy, cv2
t1 = time.process_time()
import robot_agent.vision as v
t2 = time.process_time()
v.LightClassifier()
t3 = time.process_time()
print(f"{1000 * (t1 - t0):.0f} {1000 * (t2 - t1):.1f} {1000 * (t3 - t2):.1f}")
"""


def bench_startup() -> None:
    """CPU time the light recognition adds to an agent's start-up, in a fresh interpreter."""
    root = Path(__file__).resolve().parent.parent
    done = subprocess.run(
        [sys.executable, "-c", _STARTUP], cwd=root, capture_output=True, text=True, check=True
    )
    base, vision, load = done.stdout.split()
    print(
        f"start-up CPU: numpy + cv2 import {base} ms (baseline); robot_agent.vision import "
        f"{vision} ms; model load and classifier {load} ms"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-pattern", type=int, default=100)
    parser.add_argument("--seed", type=int, default=20160700)
    parser.add_argument("--model", type=Path, default=DEFAULT_MODEL)
    parser.add_argument("--sequences", type=int, default=100)
    args = parser.parse_args()
    t0 = time.perf_counter()
    model = LightModel.load(args.model)
    load_ms = 1000 * (time.perf_counter() - t0)
    size_kib = args.model.stat().st_size / 1024
    print(f"model {args.model.name}: {size_kib:.0f} KiB, load {load_ms:.1f} ms")
    bench_startup()
    clf = LightClassifier(model)
    bench_patterns(clf, args.seed, args.per_pattern)
    bench_dark_and_empty(clf, args.seed + 1, args.per_pattern)
    bench_blinking(clf, args.seed + 2, args.sequences)


if __name__ == "__main__":
    main()
