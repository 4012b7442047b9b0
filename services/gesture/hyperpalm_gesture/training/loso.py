"""Leave one source out: train on every source but one, test on that one, for every source.

    PYTHONPATH=<torch dir> python -m hyperpalm_gesture.training.loso --config v2_3d

A source is one repository's logger (one person or a few, one webcam) or the photo set
(218 people, one camera). The out-of-source logits of every row are saved
(``build/loso/<config>.npz``); ``score`` turns them into the headline figures. The
temperature applied to a source is fitted on the other sources' out-of-source logits only,
so no row's own label ever calibrates it.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.classifier import DEFAULT_THRESHOLD
from hyperpalm_gesture.profile import augmented_samples, fit_head
from hyperpalm_gesture.training.configs import CONFIGS, DEFAULT
from hyperpalm_gesture.training.data import CLASSES, Dataset, data_root, full_dataset
from hyperpalm_gesture.training.metrics import METRICS, source_scores
from hyperpalm_gesture.training.mlp import (
    TEMPERATURES,
    TrainedMLP,
    augmented_pool,
    softmax,
    train,
)
from hyperpalm_gesture.training.synthetic import synthetic_dataset

PHOTO_SOURCES = {"sign-language-digits"}

BUILD = Path(__file__).resolve().parents[4] / "build" / "loso"
SEED = 20240613


ENROL_SHARE = 0.2  # of each class of a held-out person's rows, in logged order
ENROL_MAX = 30  # rows per class at most (a second or two of a live enrolment)


def enrol_split(data: Dataset, rows: npt.NDArray[np.int64]) -> npt.NDArray[np.bool_]:
    """Of a held-out source's rows, the first ENROL_SHARE of each class (logged order)."""
    first = np.zeros(len(rows), dtype=bool)
    for c in np.unique(data.labels[rows]):
        idx = np.flatnonzero(data.labels[rows] == c)
        first[idx[: max(1, min(ENROL_MAX, int(len(idx) * ENROL_SHARE)))]] = True
    return first


def enrolled_logits(
    model: TrainedMLP, data: Dataset, rows: npt.NDArray[np.int64]
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64]]:
    """Fit a profile head on the enrol rows of a held-out person (as ``hyperpalm enrol``
    does), and return (enrol mask, the adapted logits of every row)."""
    first = enrol_split(data, rows)
    samples = {
        CLASSES[int(c)]: data.points[rows[first & (data.labels[rows] == c)]]
        for c in np.unique(data.labels[rows])
    }
    pts, ys = augmented_samples(samples, CLASSES)
    emb = model.embedding(model.featurise(pts))
    w0, b0 = (a.astype(np.float64) for a in model.layers[-1])
    w, b = fit_head(emb, ys, w0, b0)
    adapted = model.embedding(model.featurise(data.points[rows])) @ w.T.astype(np.float64) + b
    return first, adapted


def run(
    data: Dataset, cfg: dict[str, Any], seed: int = SEED
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """(N, 6) logits, each row's from the model trained without its source; the same after
    enrolment on the first rows of that source (NaN for photos, which have one photo per
    person and gesture), and the mask of those enrol rows. A config's synthetic rows
    (``synthetic.py``) join every fold's training set and are never scored."""
    logits = np.zeros((len(data), 6))
    adapted = np.full((len(data), 6), np.nan)
    enrol_rows = np.zeros(len(data), dtype=bool)
    names = sorted(set(data.sources.tolist()))
    pool = augmented_pool(data, cfg, seed + 1)
    extra = synthetic_dataset(cfg, seed)
    extra_pool = None if extra is None else augmented_pool(extra, cfg, seed + 2)
    for i, name in enumerate(names):
        t0 = time.perf_counter()
        held = data.sources == name
        keep = np.flatnonzero(~held)
        fold, fold_pool = data.subset(keep), pool[:, keep]
        if extra is not None and extra_pool is not None:
            fold = Dataset.concat([fold, extra])
            fold_pool = np.concatenate([fold_pool, extra_pool], axis=1)
        model = train(fold, cfg, seed, pool=fold_pool)
        logits[held] = model.logits(model.featurise(data.points[held]))
        if name not in PHOTO_SOURCES:
            rows = np.flatnonzero(held)
            first, z = enrolled_logits(model, data, rows)
            adapted[rows], enrol_rows[rows] = z, first
        print(f"  [{i + 1}/{len(names)}] {name}: {held.sum()} rows, "
              f"{time.perf_counter() - t0:.1f} s", flush=True)  # fmt: skip
    return logits, adapted, enrol_rows


def nested_temperatures(
    logits: npt.NDArray[np.float64], labels: npt.NDArray[np.int64], sources: npt.NDArray[np.str_]
) -> dict[str, float]:
    """Per source, the temperature fitted on every other source's out-of-source logits.

    The negative log-likelihood of each source at each temperature of ``TEMPERATURES`` is
    summed once; a source's temperature minimises the sum over the others."""
    names = sorted(set(sources.tolist()))
    nll = np.zeros((len(names), len(TEMPERATURES)))
    for j, t in enumerate(TEMPERATURES):
        p = softmax(logits / t)
        row_nll = -np.log(np.maximum(p[np.arange(len(labels)), labels], 1e-12))
        for i, name in enumerate(names):
            nll[i, j] = row_nll[sources == name].sum()
    total = nll.sum(axis=0)
    return {
        name: float(TEMPERATURES[int(np.argmin(total - nll[i]))]) for i, name in enumerate(names)
    }


def score(
    logits: npt.NDArray[np.float64],
    data: Dataset,
    threshold: float,
    calibrate: bool = True,
    temps: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Per-source figures, then mean, worst (and which source) and pooled for each metric
    (``temps``: the nested temperatures, if already fitted)."""
    if temps is None:
        temps = nested_temperatures(logits, data.labels, data.sources) if calibrate else {}
    probs = np.zeros_like(logits)
    per: dict[str, Any] = {}
    for s in sorted(set(data.sources.tolist())):
        m = data.sources == s
        probs[m] = softmax(logits[m] / temps.get(s, 1.0))
        per[s] = source_scores(probs[m], data.labels[m], threshold)
        per[s]["temperature"] = temps.get(s, 1.0)
    summary: dict[str, Any] = {}
    for k in METRICS:
        vals = {s: v[k] for s, v in per.items() if k in v}
        worst = min(vals, key=lambda s: vals[s])
        summary[k] = {
            "mean": float(np.mean(list(vals.values()))),
            "worst": vals[worst],
            "worst_source": worst,
            "sources": len(vals),
        }
    pooled = source_scores(probs, data.labels, threshold)
    return {"threshold": threshold, "summary": summary, "pooled": pooled, "per_source": per}


def probs_calibrated(logits: npt.NDArray[np.float64], data: Dataset) -> npt.NDArray[np.float64]:
    temps = nested_temperatures(logits, data.labels, data.sources)
    t = np.array([temps[str(s)] for s in data.sources])
    return softmax(logits / t[:, None])


def logits_path(name: str) -> Path:
    return BUILD / f"{name}.npz"


def main(argv: list[str] | None = None) -> None:
    import torch

    parser = argparse.ArgumentParser(description="leave-one-source-out run of one config")
    parser.add_argument("--config", choices=[*sorted(CONFIGS), "default"], required=True)
    parser.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD)
    parser.add_argument(
        "--seed",
        type=int,
        default=SEED,
        help="another seed measures the run-to-run spread (saved as <config>_seed<N>.npz)",
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    data = full_dataset(data_root())
    name = DEFAULT if args.config == "default" else args.config
    cfg = CONFIGS[name]
    t0 = time.perf_counter()
    logits, adapted, enrol_rows = run(data, cfg, args.seed)
    BUILD.mkdir(parents=True, exist_ok=True)
    out = logits_path(name if args.seed == SEED else f"{name}_seed{args.seed}")
    np.savez_compressed(out, logits=logits, adapted=adapted, enrol_rows=enrol_rows)
    result = score(logits, data, args.threshold)
    print(json.dumps({"config": name, **result["summary"]}, indent=1))
    print(f"{time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
