"""Training data: the keypoint CSVs and the cached photo landmarks, labelled, cleaned, split.

See ../shared/data/README.md for the sources. Labels are indices into ``CLASSES``: the five
gestures in model order, then None (hand shapes outside the five).
"""

from __future__ import annotations

import csv
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.data_fetch import beside_repo, default_dest, load_manifest
from hyperpalm_schemas.hand import GESTURES, GestureLabel

CLASSES: tuple[GestureLabel, ...] = (*GESTURES, GestureLabel.NONE)
ONE, TWO, THREE, OPEN, CLOSE, NONE = range(6)

# source folder -> {CSV class index: our class}; classes left out are not used.
CSV_LABELS: dict[str, dict[int, int]] = {
    "kazuhito00": {0: OPEN, 1: CLOSE, 2: ONE},
    "00sid": {0: OPEN, 1: ONE, 2: TWO, 3: THREE, 4: NONE},
    "anisherdev": {0: OPEN, 1: CLOSE, 2: TWO},
    "shainaf": {0: OPEN, 1: CLOSE, 2: ONE, 3: NONE, 4: TWO, 5: NONE},
}
# sign-language-digits folder -> our class (3: thumb+index+middle, 6: index+middle+ring)
DIGIT_LABELS: dict[str, int] = {
    "1": ONE, "2": TWO, "3": THREE, "5": OPEN, "6": THREE,
    "0": NONE, "4": NONE, "7": NONE, "8": NONE, "9": NONE,
}  # fmt: skip
HAGRID_LABELS: dict[str, int] = {
    "fist": CLOSE,
    "one": ONE,
    "peace": TWO,
    "three": THREE,
    "three2": THREE,
    "palm": OPEN,
    "stop": OPEN,
}  # fmt: skip  (every other HaGRID class is None)

THUMB_OUT = 0.9  # thumb_reach above this: the thumb stands out from the palm
PHOTO_CACHE = Path(__file__).resolve().parents[2] / "data" / "photo_landmarks.csv"


def data_root() -> Path:
    """``$HYPERPALM_DATA``, else ``<repo>/../shared/data``, else where ``hyperpalm data fetch``
    puts it by default."""
    env = os.environ.get("HYPERPALM_DATA")
    if env:
        return Path(env)
    return beside_repo() if beside_repo().is_dir() else default_dest()


@dataclass
class Dataset:
    """Hand points (N, 21, 3) in image-axis units (z NaN where the source has none), labels
    (N,), source names, group ids (rows of one photo, or one logged run)."""

    points: npt.NDArray[np.float64]
    labels: npt.NDArray[np.int64]
    sources: npt.NDArray[np.str_]
    groups: npt.NDArray[np.str_]

    def __len__(self) -> int:
        return len(self.labels)

    def subset(self, idx: npt.NDArray[np.int64]) -> Dataset:
        return Dataset(self.points[idx], self.labels[idx], self.sources[idx], self.groups[idx])

    @staticmethod
    def concat(parts: list[Dataset]) -> Dataset:
        return Dataset(
            np.concatenate([p.points for p in parts]),
            np.concatenate([p.labels for p in parts]),
            np.concatenate([p.sources for p in parts]),
            np.concatenate([p.groups for p in parts]),
        )


def extended_fingers(points: npt.NDArray[np.float64]) -> npt.NDArray[np.int64]:
    """How many of index..pinky have the tip farther from the wrist than the PIP joint."""
    p = points[..., :2]
    d = np.linalg.norm(p - p[:, :1], axis=-1)
    tips = np.array([8, 12, 16, 20])
    return np.asarray((d[:, tips] > d[:, tips - 2]).sum(axis=1), dtype=np.int64)


def thumb_reach(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Thumb tip to middle-finger MCP, in palm lengths (wrist to middle MCP)."""
    p = points[..., :2]
    palm = np.linalg.norm(p[:, 9] - p[:, 0], axis=-1)
    reach = np.linalg.norm(p[:, 4] - p[:, 9], axis=-1)
    return np.asarray(reach / np.maximum(palm, 1e-9), dtype=np.float64)


def load_csvs(root: Path) -> Dataset:
    """All keypoint CSV rows, mapped, de-duplicated across folders, 00sid fists removed."""
    seen: dict[tuple[float, ...], int] = {}
    conflicted: set[tuple[float, ...]] = set()
    rows: list[tuple[npt.NDArray[np.float64], int, str]] = []
    for folder, mapping in CSV_LABELS.items():
        path = root / "gestures" / "keypoints" / folder / "keypoint.csv"
        with path.open(newline="") as f:
            for rec in csv.reader(f):
                if len(rec) != 43:  # anisherdev has one malformed line
                    continue
                cls = mapping.get(int(rec[0]))
                if cls is None:
                    continue
                pts = np.array(rec[1:], dtype=np.float64).reshape(21, 2)
                key = tuple(np.round(pts.ravel(), 6))
                if key in seen:
                    if seen[key] != cls:
                        conflicted.add(key)
                    continue
                seen[key] = cls
                rows.append((pts, cls, folder))
    keep = [r for r in rows if tuple(np.round(r[0].ravel(), 6)) not in conflicted]
    points = np.stack([r[0] for r in keep])
    labels = np.array([r[1] for r in keep], dtype=np.int64)
    sources = np.array([r[2] for r in keep])
    # 00sid's logger caught many fists under every label: drop its rows with no finger out.
    noisy = (sources == "00sid") & (extended_fingers(points) == 0)
    # Some of anisherdev's "Scissor" rows have the thumb out too: that is our Three
    # (thumb+index+middle), not Two, so they are ambiguous and dropped.
    noisy |= (sources == "anisherdev") & (labels == TWO) & (thumb_reach(points) > THUMB_OUT)
    idx = np.flatnonzero(~noisy)
    groups = np.array([f"{s}:{i}" for i, s in enumerate(sources)])
    return Dataset(with_nan_z(points[idx]), labels[idx], sources[idx], groups[idx])


def with_nan_z(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """(N, 21, 2) -> (N, 21, 3) with z unknown (NaN)."""
    z = np.full((*points.shape[:-1], 1), np.nan)
    return np.concatenate([points, z], axis=-1)


def load_more(root: Path, manifest: dict[str, Any] | None = None) -> Dataset:
    """The labelled CSVs of ``keypoints/more``, one source per repository (manifest order)."""
    manifest = manifest or load_manifest()
    parts = [
        load_keypoint_table(root / src["files"][0]["path"], source=src["name"])
        for src in manifest["sources"]
        if src["kind"] == "keypoints-labelled"
    ]
    data = Dataset.concat(parts)
    data.groups = np.array([f"{s}:{i}" for i, s in enumerate(data.sources)])
    return data


def load_keypoint_table(path: Path, source: str | None = None) -> Dataset:
    """A table with columns ``label, x0, y0, ..., x20, y20`` (labels ours) and ``source``
    unless ``source`` names them all, such as the sample shipped in ``tests/data``."""
    pts: list[list[float]] = []
    labels: list[int] = []
    sources: list[str] = []
    with path.open(newline="") as f:
        for rec in csv.DictReader(f):
            pts.append([float(rec[f"{a}{i}"]) for i in range(21) for a in "xy"])
            labels.append(CLASSES.index(GestureLabel(rec["label"])))
            sources.append(source or rec["source"])
    points = np.array(pts, dtype=np.float64).reshape(-1, 21, 2)
    groups = np.array([f"{s}:{i}" for i, s in enumerate(sources)])
    return Dataset(with_nan_z(points), np.array(labels, dtype=np.int64), np.array(sources), groups)


def full_dataset(root: Path) -> Dataset:
    """Every keypoint CSV source plus the Sign-Language-Digits photo landmarks (HaGRID is
    held out for evaluation)."""
    photos = load_photo_cache(source="sign-language-digits")
    return Dataset.concat([load_csvs(root), load_more(root), photos])


def load_photo_cache(path: Path = PHOTO_CACHE, source: str | None = None) -> Dataset:
    """Photo landmarks cached by ``extract_photos`` (pixels, detected hands only)."""
    pts, labels, sources, groups = [], [], [], []
    with path.open(newline="") as f:
        for rec in csv.DictReader(f):
            if source is not None and rec["source"] != source:
                continue
            pts.append([[float(rec.get(f"{a}{i}", "nan")) for a in "xyz"] for i in range(21)])
            labels.append(CLASSES.index(GestureLabel(rec["label"])))
            sources.append(rec["source"])
            groups.append(rec["file"])
    return Dataset(
        np.array(pts, dtype=np.float64).reshape(-1, 21, 3),
        np.array(labels, dtype=np.int64),
        np.array(sources),
        np.array(groups),
    )


def stratified_split(
    data: Dataset, test_fraction: float, seed: int
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Train/test indices, stratified by (label, source), whole groups on one side."""
    rng = np.random.default_rng(seed)
    train: list[int] = []
    test: list[int] = []
    strata = np.char.add(data.labels.astype(str), np.char.add("|", data.sources.astype(str)))
    for stratum in sorted(set(strata.tolist())):
        members = np.flatnonzero(strata == stratum)
        group_names = sorted(set(data.groups[members].tolist()))
        rng.shuffle(group_names)
        n_test = round(len(group_names) * test_fraction)
        test_groups = set(group_names[:n_test])
        for i in members:
            (test if data.groups[i] in test_groups else train).append(int(i))
    return np.array(sorted(train), dtype=np.int64), np.array(sorted(test), dtype=np.int64)
