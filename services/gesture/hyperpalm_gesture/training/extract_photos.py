"""Run the hand landmarker over the shared photos once and cache the landmarks as CSV.

The cache (services/gesture/data/photo_landmarks.csv) is committed, so training is
reproducible without MediaPipe. Photos: Sign-Language-Digits (ardamavi, Apache-2.0) and
HaGRID samples (hukenovs/hagrid, CC BY-SA 4.0 variant); see data/README.md.

    python -m hyperpalm_gesture.training.extract_photos
"""

from __future__ import annotations

import argparse
import csv
from collections.abc import Iterator
from pathlib import Path

import cv2
import numpy as np

from hyperpalm_gesture.landmarker import HandLandmarker, pad_border
from hyperpalm_gesture.training.data import (
    CLASSES,
    DIGIT_LABELS,
    HAGRID_LABELS,
    NONE,
    PHOTO_CACHE,
    data_root,
)

PAD_TO = 200  # the 100x100 digit photos need a border before the palm detector sees a hand
FIELDS = ["source", "file", "label", "handedness", "score"] + [
    f"{a}{i}" for i in range(21) for a in "xyz"
]


def photos(root: Path) -> Iterator[tuple[str, Path, int]]:
    """(source, path, class) for every photo with a known label."""
    digits = root / "gestures" / "images" / "sign-language-digits"
    for folder in sorted(DIGIT_LABELS):
        for path in sorted((digits / folder).glob("*.JPG")):
            yield "sign-language-digits", path, DIGIT_LABELS[folder]
    for path in sorted((root / "gestures" / "images" / "hagrid-samples").glob("*.jpg")):
        yield "hagrid", path, HAGRID_LABELS.get(path.stem, NONE)


def extract(root: Path, out: Path, task: Path | None = None) -> tuple[int, int]:
    """Write the cache; returns (photos seen, hands found)."""
    seen = found = 0
    out.parent.mkdir(parents=True, exist_ok=True)
    with HandLandmarker(task, video=False) as landmarker, out.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(FIELDS)
        for source, path, cls in photos(root):
            seen += 1
            bgr = cv2.imread(str(path))
            if bgr is None:
                continue
            padded, dx, dy = pad_border(np.asarray(bgr, dtype=np.uint8), PAD_TO)
            hands = landmarker.detect(padded)
            if not hands:
                continue
            found += 1
            hand = hands[0]
            pts = hand.points_px - np.array([dx, dy, 0.0], dtype=np.float64)
            rel = path.relative_to(root).as_posix()
            coords = [f"{v:.2f}" for v in pts.ravel()]
            side = hand.handedness or ""
            writer.writerow([source, rel, CLASSES[cls].value, side, f"{hand.score:.3f}", *coords])
    return seen, found


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="cache landmarks of the shared photos")
    parser.add_argument("--out", type=Path, default=PHOTO_CACHE)
    parser.add_argument("--task", type=Path, default=None, help="HandLandmarker .task file")
    args = parser.parse_args(argv)
    seen, found = extract(data_root(), args.out, args.task)
    print(f"{found}/{seen} photos with a hand -> {args.out}")


if __name__ == "__main__":
    main()
