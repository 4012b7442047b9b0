"""The model variants compared by leave-one-source-out (see MODEL_CARD.md for the figures)."""

from __future__ import annotations

from typing import Any

from hyperpalm_gesture.training.mlp import PAPER

FAST = {"epochs": 20, "batch": 512, "lr": 3e-3}  # the same recipe for every variant


def variant(name: str, **changes: Any) -> dict[str, Any]:
    return {**PAPER, **FAST, "name": name, **changes}


DEFAULT = "v2_3d"  # the variant shipped as the default model (chosen on LOSO)
THREE_D = {"augment": "3d", "tilt_deg": 50.0, "finger_sigma": 0.10}
# a smaller network in bigger batches: a third of the paper's compute per epoch
SMALL = {"hidden": [128, 64], "batch": 1024, "lr": 4e-3, "epochs": 16}
SYN_THIN = {"One": 1500, "Three": 1500}
SYN_ALL = {"One": 1500, "Two": 800, "Three": 1500, "Open": 800, "Close": 800, "None": 2000}
CONFIGS: dict[str, dict[str, Any]] = {
    c["name"]: c
    for c in (
        variant("paper"),
        variant("v2_2d", features="v2", **SMALL),
        variant("v2_3d", features="v2", **THREE_D, **SMALL),
        variant("v2_3d_bal", features="v2", source_balance=0.5, **THREE_D, **SMALL),
        # synthetic hands (``synthetic.py``): the thin classes only, or every class
        variant("v2_3d_syn", features="v2", synthetic=SYN_THIN, **THREE_D, **SMALL),
        variant("v2_3d_syn_all", features="v2", synthetic=SYN_ALL, **THREE_D, **SMALL),
    )
}
