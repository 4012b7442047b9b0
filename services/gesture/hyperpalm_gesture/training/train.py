"""Train the shipped gesture models and export them as ONNX (torch, CPU, training only).

    PYTHONPATH=<torch dir> python -m hyperpalm_gesture.training.train

For each of ``paper`` (the paper's 62-256-128 MLP) and the default variant
(``configs.DEFAULT``, chosen by leave-one-source-out, see ``loso.py``):

1. the softmax temperature is fitted on out-of-source logits: the sources are cut into
   five folds, a model trained on four folds scores the fifth (or, with
   ``--temperature-from-loso``, the 43-fold logits ``loso.py`` saved; without them, as in a
   fresh clone, the committed model's temperature when it was made by the same recipe);
2. the model is trained on every row of every source, the temperature folded into its last
   layer, and it is written to ``hyperpalm_gesture/models`` with its metadata;
3. the same recipe is trained on a 75 % random split and scored on the other 25 %
   (``reports/random_split_<variant>.json``), the secondary figure.

Fixed seed and one thread: the same command writes the same bytes on the same machine.

A quick run (``make train-gesture GESTURE_TRAIN_ARGS="--epochs 2 --out build/gesture-quick"``)
trains fewer epochs and writes its models and split scores under ``--out`` instead of the
package; ``--rows CSV`` trains on a keypoint table such as ``tests/data/keypoints_sample.csv``
instead of the data folder.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.classifier import DEFAULT_THRESHOLD, MODELS
from hyperpalm_gesture.training.configs import CONFIGS, DEFAULT
from hyperpalm_gesture.training.data import (
    CLASSES,
    Dataset,
    data_root,
    full_dataset,
    load_keypoint_table,
    stratified_split,
)
from hyperpalm_gesture.training.export import export_layers
from hyperpalm_gesture.training.loso import logits_path
from hyperpalm_gesture.training.metrics import source_scores
from hyperpalm_gesture.training.mlp import TrainedMLP, fit_temperature, softmax, train
from hyperpalm_gesture.training.synthetic import with_synthetic

SEED = 20240613
TEST_FRACTION = 0.25
FOLDS = 5
REPORT_DIR = Path(__file__).resolve().parents[2] / "reports"


def source_folds(data: Dataset, folds: int, seed: int) -> npt.NDArray[np.int64]:
    """A fold number per row; every source in one fold, folds of similar size."""
    names = sorted(set(data.sources.tolist()))
    rng = np.random.default_rng(seed)
    rng.shuffle(names)
    sizes = {n: int((data.sources == n).sum()) for n in names}
    load = [0] * folds
    fold_of: dict[str, int] = {}
    for n in sorted(names, key=lambda n: -sizes[n]):
        k = int(np.argmin(load))
        fold_of[n] = k
        load[k] += sizes[n]
    return np.array([fold_of[str(s)] for s in data.sources], dtype=np.int64)


def out_of_source_logits(data: Dataset, cfg: dict[str, Any], seed: int) -> Any:
    folds = source_folds(data, FOLDS, seed)
    logits = np.zeros((len(data), len(CLASSES)))
    for k in range(FOLDS):
        held = folds == k
        model = train(with_synthetic(data.subset(np.flatnonzero(~held)), cfg, seed), cfg, seed)
        logits[held] = model.logits(model.featurise(data.points[held]))
    return logits


def with_temperature(model: TrainedMLP, t: float) -> TrainedMLP:
    """The temperature folded into the last layer: softmax(z / t) with no extra op."""
    layers = list(model.layers)
    w, b = layers[-1]
    layers[-1] = ((w / t).astype(np.float32), (b / t).astype(np.float32))
    return TrainedMLP(layers, model.config, 1.0)


def committed_temperature(model: Path, cfg: dict[str, Any], n: int, seed: int) -> float | None:
    """The temperature of the committed model, if it was made by this very recipe (config,
    rows, seed): it was fitted on the 43-fold out-of-source logits, which a fresh clone does
    not have (``build/loso``), and the same recipe gives the same weights, so a fresh clone
    writes the same model. None if the recipe differs."""
    path = model.with_suffix(".json")
    if not path.is_file():
        return None
    meta = json.loads(path.read_text())
    same = meta.get("config") == cfg and meta.get("seed") == seed
    if not same or meta.get("samples", {}).get("train") != n:
        return None
    print(f"{cfg['name']}: the committed model's LOSO temperature ({path.name}); "
          "make loso-gesture refits it")  # fmt: skip
    return float(meta["temperature"])


def metadata(model: TrainedMLP, cfg: dict[str, Any], t: float, n: int, seed: int) -> Any:
    w, b = model.layers[-1]
    return {
        "classes": [c.value for c in CLASSES],
        "variant": cfg["name"],
        "feature_set": cfg["features"],
        "threshold": DEFAULT_THRESHOLD,
        "temperature": t,
        "seed": seed,
        "config": cfg,
        "samples": {"train": n},
        "head": {"weight": w.astype(float).round(7).tolist(), "bias": b.astype(float).tolist()},
    }


def random_split_scores(data: Dataset, cfg: dict[str, Any], seed: int, t: float) -> Any:
    tr, te = stratified_split(data, TEST_FRACTION, seed)
    model = train(with_synthetic(data.subset(tr), cfg, seed), cfg, seed)
    test = data.subset(te)
    probs = softmax(model.logits(model.featurise(test.points)) / t)
    return source_scores(probs, test.labels, DEFAULT_THRESHOLD)


def main(argv: list[str] | None = None) -> None:
    import torch

    parser = argparse.ArgumentParser(description="train the gesture models and export ONNX")
    parser.add_argument("--seed", type=int, default=SEED)
    parser.add_argument("--only", choices=["default", "paper"], default=None)
    parser.add_argument("--no-split", action="store_true", help="skip the random-split score")
    parser.add_argument(
        "--temperature-from-loso",
        action="store_true",
        help="fit the temperature on build/loso/<variant>.npz (43 folds) instead of 5 folds",
    )
    parser.add_argument("--epochs", type=int, default=None, help="override every config's")
    parser.add_argument(
        "--out",
        type=Path,
        default=None,
        help="write the models and split scores here, not into the package (quick runs)",
    )
    parser.add_argument(
        "--rows",
        type=Path,
        default=None,
        help="train on this keypoint table (source,label,x0..y20) instead of the data folder",
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(1)  # one thread: the same float sums, so the same weights
    torch.use_deterministic_algorithms(True)

    data = load_keypoint_table(args.rows) if args.rows else full_dataset(data_root())
    print(f"{len(data)} rows from {len(set(data.sources.tolist()))} sources")
    report_dir = REPORT_DIR if args.out is None else args.out
    for variant, base in (("default", CONFIGS[DEFAULT]), ("paper", CONFIGS["paper"])):
        if args.only and variant != args.only:
            continue
        cfg = base if args.epochs is None else {**base, "epochs": args.epochs}
        out = MODELS[variant] if args.out is None else args.out / MODELS[variant].name
        t0 = time.perf_counter()
        loso = logits_path(cfg["name"])
        oos = None
        t = None
        if args.temperature_from_loso and args.epochs is None and args.rows is None:
            if loso.is_file():
                with np.load(loso) as z:
                    oos = z["logits"] if len(z["logits"]) == len(data) else None
            else:
                t = committed_temperature(MODELS[variant], cfg, len(data), args.seed)
        if t is None:
            if oos is None:
                oos = out_of_source_logits(data, cfg, args.seed)
            t = fit_temperature(oos, data.labels)
        rows = with_synthetic(data, cfg, args.seed)
        model = with_temperature(train(rows, cfg, args.seed), t)
        meta = metadata(model, cfg, t, len(data), args.seed)
        if len(rows) > len(data):
            meta["samples"]["synthetic"] = len(rows) - len(data)
        export_layers(model.layers, out, meta)
        if not args.no_split:
            split = random_split_scores(data, cfg, args.seed, t)
            report_dir.mkdir(parents=True, exist_ok=True)
            path = report_dir / f"random_split_{variant}.json"
            path.write_text(json.dumps({cfg["name"]: split}, indent=1) + "\n")
        print(f"{variant} ({cfg['name']}): temperature {t:.3f}, "
              f"{time.perf_counter() - t0:.0f} s -> {out}")  # fmt: skip


if __name__ == "__main__":
    main()
