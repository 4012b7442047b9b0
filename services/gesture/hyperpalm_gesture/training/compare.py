"""Leave-one-source-out figures of saved runs side by side, to more digits than the report.

    python -m hyperpalm_gesture.training.compare v2_3d v2_3d_syn v2_3d_seed7 v2_3d_syn_seed7

Each name is a ``build/loso/<name>.npz`` that ``loso.py`` saved (``--seed N`` runs are
``<config>_seed<N>``). Per run: mean and worst source of accuracy, acceptance of true
gestures and rejection of None, temperatures nested as in the report.
"""

from __future__ import annotations

import argparse

import numpy as np

from hyperpalm_gesture.classifier import DEFAULT_THRESHOLD
from hyperpalm_gesture.training.data import data_root, full_dataset
from hyperpalm_gesture.training.loso import logits_path, score

SHOWN = ("accuracy", "accepted", "rejected")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="compare saved leave-one-source-out runs")
    parser.add_argument("runs", nargs="+")
    parser.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD)
    args = parser.parse_args(argv)
    data = full_dataset(data_root())
    print("| run | " + " | ".join(f"{k} mean / worst (source)" for k in SHOWN) + " |")
    print("|---" * (len(SHOWN) + 1) + "|")
    for name in args.runs:
        with np.load(logits_path(name)) as z:
            summary = score(z["logits"], data, args.threshold)["summary"]
        cells = [
            f"{100 * summary[k]['mean']:.2f} / {100 * summary[k]['worst']:.2f} % "
            f"({summary[k]['worst_source'].split('/')[0]})"
            for k in SHOWN
        ]
        print(f"| `{name}` | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
