"""Train the light-signal model on images rendered by the simulator's camera.

    nice -n 19 python -m tools.train_light_model [--per-code 150] [--seed 1] [--out PATH]

1. Render a labelled set (tools.light_dataset): every lamp combination 0..7 ``--per-code``
   times plus images without a tower; split 70 / 15 / 15 % into training, validation and test
   images as the thesis did.
2. Tower detector: a linear SVM (L2-regularised squared hinge, solved in numpy) on HOG windows:
   positives are the pyramid windows that best fit the labelled tower boxes, negatives random
   windows away from every tower, then two rounds of hard negatives (windows the detector
   scored high). The threshold is set on the validation images.
3. Classifier: a feed-forward network (one logistic hidden layer, softmax over the eight
   combinations; Adam on the cross-entropy with weight decay, early stopping on the validation
   set) on the windows the trained detector finds in the training images, plus jittered
   labelled boxes.
4. Print the figures on the test images and write the model (package data by default).
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from robot_agent.vision.classifier import LightClassifier, patch_features
from robot_agent.vision.detector import best_window
from robot_agent.vision.hog import FEATURE_DIM, Box, Level, feature_pyramid
from robot_agent.vision.model import DEFAULT_MODEL, LightModel
from tools.light_dataset import Sample, render_empty, samples

Floats = npt.NDArray[np.float32]
Image = npt.NDArray[np.uint8]


@dataclass(slots=True)
class Item:
    """A training image (box None: no tower in view). Pyramids are recomputed when needed:
    kept for every image they would take gigabytes."""

    image: Image
    code: int
    box: Box | None
    others: tuple[Box, ...]

    @property
    def levels(self) -> list[Level]:
        return feature_pyramid(self.image)


def _items(images: list[Sample], empties: list[Image]) -> list[Item]:
    out = [Item(s.image, s.code, s.box, s.others) for s in images]
    out += [Item(e, -1, None, ()) for e in empties]
    return out


def _best_fit(levels: list[Level], box: Box) -> tuple[int, int, int] | None:
    """The pyramid window (level, row, col) that best overlaps a labelled box."""
    best: tuple[float, tuple[int, int, int]] | None = None
    for i, level in enumerate(levels):
        ny, nx = level.positions
        if ny == 0 or nx == 0:
            continue
        row = min(max(round(box.y / level.cell), 0), ny - 1)
        col = min(max(round(box.x / level.cell), 0), nx - 1)
        for r in range(max(row - 1, 0), min(row + 2, ny)):
            for c in range(max(col - 1, 0), min(col + 2, nx)):
                iou = level.box(r, c).iou(box)
                if best is None or iou > best[0]:
                    best = (iou, (i, r, c))
    return best[1] if best is not None and best[0] >= 0.5 else None


def _clear(item: Item, box: Box, limit: float = 0.3) -> bool:
    """Whether a window is far enough from every tower to be a negative."""
    towers = ((item.box,) if item.box is not None else ()) + item.others
    return all(box.iou(t) < limit for t in towers)


def _random_negatives(
    item: Item, levels: list[Level], rng: np.random.Generator, n: int
) -> list[Floats]:
    out: list[Floats] = []
    for _ in range(4 * n):
        if len(out) >= n:
            break
        level = levels[int(rng.integers(len(levels)))]
        ny, nx = level.positions
        if ny == 0 or nx == 0:
            continue
        r, c = int(rng.integers(ny)), int(rng.integers(nx))
        if _clear(item, level.box(r, c)):
            out.append(level.window(r, c))
    return out


def _hard_negatives(item: Item, w: Floats, b: float, n: int) -> list[Floats]:
    """The highest-scoring windows away from every tower (score above -1)."""
    found: list[tuple[float, Floats]] = []
    for level in item.levels:
        scores = level.scores(w, b)
        if scores.size == 0:
            continue
        flat = np.argsort(scores, axis=None)[::-1][: 4 * n]
        for k in flat.tolist():
            r, c = divmod(int(k), scores.shape[1])
            s = float(scores[r, c])
            if s < -1.0:
                break
            if _clear(item, level.box(r, c)):
                found.append((s, level.window(r, c)))
    found.sort(key=lambda t: -t[0])
    return [f.copy() for _, f in found[:n]]


def train_svm(
    x: Floats, y: Floats, lam: float = 1e-4, iterations: int = 30
) -> tuple[Floats, float]:
    """Linear L2-SVM (squared hinge, classes weighted equally, bias not regularised) by the
    finite Newton method of Keerthi and DeCoste: on the current set of margin violators the
    objective is quadratic, so solve it, step with backtracking, repeat until the set holds."""
    n, d = x.shape
    x1 = np.concatenate([x, np.ones((n, 1), dtype=np.float32)], axis=1).astype(np.float64)
    pos = y > 0
    c = np.where(pos, 0.5 / max(int(pos.sum()), 1), 0.5 / max(int((~pos).sum()), 1))
    reg = np.full(d + 1, lam)
    reg[-1] = 1e-9
    yd = y.astype(np.float64)

    def objective(wf: npt.NDArray[np.float64]) -> float:
        m = np.maximum(1.0 - yd * (x1 @ wf), 0.0)
        return float(0.5 * (reg * wf * wf).sum() + (c * m * m).sum())

    wf = np.zeros(d + 1)
    active = np.ones(n, dtype=bool)
    for _ in range(iterations):
        xa, ca, ya = x1[active], c[active], yd[active]
        hess = 2.0 * (xa.T @ (ca[:, None] * xa)) + np.diag(reg)
        target = np.linalg.solve(hess, 2.0 * (xa.T @ (ca * ya)))
        step, f0 = 1.0, objective(wf)
        while step > 1e-4 and objective(wf + step * (target - wf)) > f0:
            step *= 0.5
        wf = wf + step * (target - wf)
        now = 1.0 - yd * (x1 @ wf) > 0
        if np.array_equal(now, active):
            break
        active = now
    return wf[:-1].astype(np.float32), float(wf[-1])


def train_detector(
    items: list[Item], rng: np.random.Generator, rounds: int = 2
) -> tuple[Floats, float]:
    """SVM weights and bias, with ``rounds`` of hard negative mining."""
    pos: list[Floats] = []
    neg: list[Floats] = []
    for it in items:
        levels = it.levels
        if it.box is not None:
            fit = _best_fit(levels, it.box)
            if fit is not None:
                i, r, c = fit
                pos.append(levels[i].window(r, c).copy())
        neg += [f.copy() for f in _random_negatives(it, levels, rng, 12)]
    w, b = np.zeros(FEATURE_DIM, dtype=np.float32), 0.0
    for k in range(rounds + 1):
        x = np.stack(pos + neg).astype(np.float32)
        y = np.concatenate([np.ones(len(pos)), -np.ones(len(neg))]).astype(np.float32)
        w, b = train_svm(x, y)
        s = x @ w + b
        print(
            f"  detector round {k}: {len(pos)} positives, {len(neg)} negatives; "
            f"train error pos {float((s[: len(pos)] < 0).mean()):.4f} "
            f"neg {float((s[len(pos) :] >= 0).mean()):.4f}"
        )
        if k < rounds:
            for it in items:
                neg += _hard_negatives(it, w, b, 3)
    return w, b


def _detections(items: list[Item], w: Floats, b: float) -> list[tuple[float, float]]:
    """(best score, IoU with the labelled tower; -1 without one) per image."""
    out = []
    for it in items:
        d = best_window(it.levels, w, b)
        iou = d.box.iou(it.box) if it.box is not None else -1.0
        out.append((d.score, iou))
    return out


def choose_threshold(items: list[Item], w: Floats, b: float) -> float:
    """Midway between the empty images' best scores and the towers' (validation images)."""
    det = _detections(items, w, b)
    tower = sorted(s for s, iou in det if iou >= 0.0)
    empty = sorted(s for s, iou in det if iou < 0.0)
    lo_tower = tower[max(0, len(tower) // 500)]  # the 0.2 % quantile of the towers' scores
    hi_empty = empty[-1] if empty else lo_tower - 2.0
    print(f"  tower scores >= {lo_tower:.3f} (0.2 %); empty images' best <= {hi_empty:.3f}")
    return (lo_tower + hi_empty) / 2 if hi_empty < lo_tower else lo_tower


def _jitter(box: Box, rng: np.random.Generator) -> Box:
    s = float(np.exp(rng.normal(0.0, 0.08)))
    w, h = box.w * s, box.h * s
    cx = box.x + box.w / 2 + float(rng.normal(0.0, 0.08)) * box.w
    cy = box.y + box.h / 2 + float(rng.normal(0.0, 0.04)) * box.h
    return Box(cx - w / 2, cy - h / 2, w, h)


def classifier_set(
    items: list[Item], w: Floats, b: float, rng: np.random.Generator, jitters: int
) -> tuple[Floats, npt.NDArray[np.int64]]:
    """Patch features of detected windows (IoU >= 0.4) and jittered labelled boxes."""
    xs: list[Floats] = []
    ys: list[int] = []
    for it in items:
        if it.box is None:
            continue
        d = best_window(it.levels, w, b)
        if d.box.iou(it.box) >= 0.4:
            xs.append(patch_features(it.image, d.box))
            ys.append(it.code)
        for _ in range(jitters):
            xs.append(patch_features(it.image, _jitter(it.box, rng)))
            ys.append(it.code)
    return np.stack(xs).astype(np.float32), np.array(ys, dtype=np.int64)


def train_network(
    xt: Floats,
    yt: npt.NDArray[np.int64],
    xv: Floats,
    yv: npt.NDArray[np.int64],
    rng: np.random.Generator,
    hidden: int = 16,
    epochs: int = 1500,
) -> dict[str, Floats]:
    """One logistic hidden layer, softmax output; Adam, weight decay, early stopping."""
    mean = xt.mean(axis=0).astype(np.float32)
    scale = (xt.std(axis=0) + 0.02).astype(np.float32)
    zt, zv = (xt - mean) / scale, (xv - mean) / scale
    d = xt.shape[1]
    p = {
        "w1": (rng.normal(0, 1 / math.sqrt(d), (d, hidden))).astype(np.float32),
        "b1": np.zeros(hidden, dtype=np.float32),
        "w2": (rng.normal(0, 1 / math.sqrt(hidden), (hidden, 8))).astype(np.float32),
        "b2": np.zeros(8, dtype=np.float32),
    }
    m = {k: np.zeros_like(a) for k, a in p.items()}
    v = {k: np.zeros_like(a) for k, a in p.items()}
    onehot = np.eye(8, dtype=np.float32)[yt]
    decay, lr = 1e-4, 0.01
    best: tuple[float, dict[str, Floats]] = (float("inf"), {k: a.copy() for k, a in p.items()})

    def forward(z: Floats, q: dict[str, Floats]) -> tuple[Floats, Floats]:
        h = 1.0 / (1.0 + np.exp(-(z @ q["w1"] + q["b1"])))
        lg = h @ q["w2"] + q["b2"]
        lg = lg - lg.max(axis=1, keepdims=True)
        e = np.exp(lg)
        return h.astype(np.float32), (e / e.sum(axis=1, keepdims=True)).astype(np.float32)

    for t in range(1, epochs + 1):
        h, prob = forward(zt, p)
        g_out = (prob - onehot) / len(yt)
        g_h = (g_out @ p["w2"].T) * h * (1 - h)
        grads = {
            "w2": h.T @ g_out + decay * p["w2"],
            "b2": g_out.sum(axis=0),
            "w1": zt.T @ g_h + decay * p["w1"],
            "b1": g_h.sum(axis=0),
        }
        for k, g in grads.items():
            m[k] = 0.9 * m[k] + 0.1 * g
            v[k] = 0.999 * v[k] + 0.001 * g * g
            p[k] = (
                p[k] - lr * (m[k] / (1 - 0.9**t)) / (np.sqrt(v[k] / (1 - 0.999**t)) + 1e-8)
            ).astype(np.float32)
        if t % 25 == 0:
            _, pv = forward(zv, p)
            loss = float(-np.log(pv[np.arange(len(yv)), yv] + 1e-9).mean())
            if loss < best[0]:
                best = (loss, {k: a.copy() for k, a in p.items()})
            if t % 250 == 0:
                acc = float((pv.argmax(axis=1) == yv).mean())
                print(f"  epoch {t}: validation loss {loss:.4f}, accuracy {acc:.4f}")
    out = dict(best[1])
    out["mean"], out["scale"] = mean, scale
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--per-code", type=int, default=150, help="images per lamp combination")
    parser.add_argument("--empty", type=int, default=300, help="images without a tower")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=DEFAULT_MODEL)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed + 1000)
    t0 = time.perf_counter()
    shots = list(samples(args.seed, tuple(range(8)), args.per_code))
    empties = [render_empty(rng) for _ in range(args.empty)]
    order = rng.permutation(len(shots))
    e_order = rng.permutation(len(empties))
    split = [int(0.7 * len(shots)), int(0.85 * len(shots))]
    e_split = [int(0.7 * len(empties)), int(0.85 * len(empties))]
    parts = []
    for lo, hi, elo, ehi in (
        (0, split[0], 0, e_split[0]),
        (split[0], split[1], e_split[0], e_split[1]),
        (split[1], len(shots), e_split[1], len(empties)),
    ):
        parts.append(
            _items(
                [shots[i] for i in order[lo:hi].tolist()],
                [empties[i] for i in e_order[elo:ehi].tolist()],
            )
        )
    train, val, test = parts
    print(f"rendered {len(shots)} + {len(empties)} images in {time.perf_counter() - t0:.1f} s")
    print("detector:")
    w, b = train_detector(train, rng)
    threshold = choose_threshold(val, w, b)
    print("classifier:")
    xt, yt = classifier_set(train, w, b, rng, jitters=2)
    xv, yv = classifier_set(val, w, b, rng, jitters=0)
    net = train_network(xt, yt, xv, yv, rng)
    model = LightModel(
        svm_weights=w,
        svm_bias=b,
        threshold=threshold,
        mean=net["mean"],
        scale=net["scale"],
        hidden_weights=net["w1"],
        hidden_bias=net["b1"],
        output_weights=net["w2"],
        output_bias=net["b2"],
        info={"seed": args.seed, "per_code": args.per_code, "empty": args.empty},
    )
    clf = LightClassifier(model)
    right = sum(1 for it in test if it.box is not None and clf.classify(it.image).code == it.code)
    towers = sum(1 for it in test if it.box is not None)
    false_pos = sum(1 for it in test if it.box is None and clf.classify(it.image).found)
    n_empty = sum(1 for it in test if it.box is None)
    print(
        f"test: {right}/{towers} combinations right; {false_pos}/{n_empty} towers in empty images"
    )
    model.info.update({"test_right": right, "test_towers": towers, "test_false_towers": false_pos})
    model.save(args.out)
    print(f"wrote {args.out} ({args.out.stat().st_size} bytes) in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
