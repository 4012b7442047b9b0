"""Throughput of the gesture pipeline on real photos, on this machine.

    python services/gesture/bench/bench_gesture.py [--frames 200]

Prints frames per second of the hand landmarker (video mode, HaGRID 384x384 photos and
padded 200x200 sign-language photos), of the features, of the classifier, and of the whole
per-frame path, plus the classifier's latency alone in µs. The baseline in the same run is
a plain 62x256x128x6 matrix product in numpy, so the ratio says what onnxruntime's call adds.
"""

from __future__ import annotations

import argparse
import itertools
import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np

from hyperpalm_gesture.classifier import GestureClassifier
from hyperpalm_gesture.features import features
from hyperpalm_gesture.landmarker import HandLandmarker, pad_border
from hyperpalm_gesture.training.data import data_root, load_photo_cache


def timed(fn: Callable[[], object], n: int) -> list[float]:
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def summary(name: str, seconds: list[float]) -> None:
    med = statistics.median(seconds)
    p95 = sorted(seconds)[int(0.95 * (len(seconds) - 1))]
    print(f"{name:<44} {1 / med:9.1f} /s   median {med * 1e6:9.1f} µs   p95 {p95 * 1e6:9.1f} µs")


def load_images(root: Path, limit: int) -> dict[str, list[np.ndarray]]:
    img = root / "gestures" / "images"
    hagrid = [cv2.imread(str(p)) for p in sorted((img / "hagrid-samples").glob("*.jpg"))]
    digits = sorted((img / "sign-language-digits").glob("*/*.JPG"))[:: max(1, 2062 // limit)]
    small = [pad_border(np.asarray(cv2.imread(str(p)), np.uint8), 200)[0] for p in digits]
    return {"hagrid 384x384": [np.asarray(i, np.uint8) for i in hagrid], "digits 200x200": small}


def bench_landmarker(name: str, images: list[np.ndarray], n: int, clf: GestureClassifier) -> None:
    """Video-mode landmarker on ``n`` frames, each photo held for 10 frames like a video."""
    frames = [images[(i // 10) % len(images)] for i in range(n)]
    found: list = []
    with HandLandmarker(video=True) as lm:
        lm.detect(frames[0], 0)  # warm up
        ts = iter(range(33, 10**9, 33))
        secs = timed(lambda: found.append(lm.detect(frames[len(found)], next(ts))), n)
    detected = [h[0] for h in found if h]
    summary(f"landmarker (video mode), {name}", secs)
    print(f"  hands found in {len(detected)}/{n} frames")
    if detected:
        it = iter(detected * 10)
        post = timed(lambda: clf.predict(next(it).points_px), len(detected) * 10)
        med = statistics.median(secs) + statistics.median(post)
        print(f"  whole frame (landmarker + features + classifier): {1 / med:.1f} fps")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=200)
    args = parser.parse_args()
    print(f"cpu cores: {os.cpu_count()}, frames per case: {args.frames}")
    clf = GestureClassifier.load()
    print(f"model: {clf.model_path.name} ({clf.metadata['variant']}, {clf.num_features} features)")
    hands = load_photo_cache().points
    one = hands[0]
    feat = clf.features(one)[None, :]
    rng = np.random.default_rng(0)
    sizes = [clf.num_features, *clf.metadata["config"]["hidden"], 6]
    layers = [rng.normal(size=s).astype(np.float32) for s in itertools.pairwise(sizes)]

    def numpy_mlp() -> object:
        h = feat
        for w in layers:
            h = np.maximum(h @ w, 0)
        return h

    n = args.frames * 10
    timed(lambda: clf.predict(one), 50)  # warm up
    summary(f"features {clf.feature_set} (one hand)", timed(lambda: clf.features(one), n))
    summary("features paper (one hand)", timed(lambda: features(one), n))
    base = timed(numpy_mlp, n)
    onnx = timed(lambda: clf.probabilities(feat), n)
    summary("baseline: numpy MLP matmuls (one hand)", base)
    summary("classifier: onnxruntime session.run", onnx)
    summary("classifier: predict() incl. features", timed(lambda: clf.predict(one), n))
    print(f"onnxruntime / numpy-baseline latency ratio: "
          f"{statistics.median(onnx) / statistics.median(base):.2f}")  # fmt: skip
    batch = clf.features(hands)
    t = timed(lambda: clf.probabilities(batch), 20)
    print(f"classifier batch of {len(batch)}: {len(batch) / statistics.median(t):,.0f} hands/s")

    root = data_root()
    if not (root / "gestures").is_dir():
        print(f"no shared data at {root}: landmarker skipped")
        return
    for name, images in load_images(root, args.frames).items():
        bench_landmarker(name, images, args.frames, clf)


if __name__ == "__main__":
    main()
