"""Write the trained MLP as a small ONNX graph: batch norm folded into the Gemms, softmax out.

Building the graph with ``onnx.helper`` instead of torch's exporter keeps the file tiny,
byte-stable for the same weights, and free of exporter version quirks.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

OPSET = 17


def fold_layers(model: Any) -> list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]]:
    """(W, b) per Linear of a Linear-BN-ReLU-...-Linear torch Sequential, BN folded in."""
    from torch import nn

    layers: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]] = []
    modules = list(model)
    for i, m in enumerate(modules):
        if not isinstance(m, nn.Linear):
            continue
        w = m.weight.detach().double().numpy()
        b = m.bias.detach().double().numpy()
        nxt = modules[i + 1] if i + 1 < len(modules) else None
        if isinstance(nxt, nn.BatchNorm1d):
            assert nxt.running_mean is not None and nxt.running_var is not None
            g = nxt.weight.detach().double().numpy() / np.sqrt(
                nxt.running_var.detach().double().numpy() + nxt.eps
            )
            w = w * g[:, None]
            b = (
                b - nxt.running_mean.detach().double().numpy()
            ) * g + nxt.bias.detach().double().numpy()
        layers.append((w.astype(np.float32), b.astype(np.float32)))
    return layers


def build_graph(layers: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]]) -> Any:
    """ONNX model: features (N, F) -> probabilities (N, K), and ``embedding`` (N, H), the last
    hidden layer, which a user profile's head (``profile.py``) reads instead."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes, inits = [], []
    x = "features"
    for i, (w, b) in enumerate(layers):
        inits += [numpy_helper.from_array(w, f"W{i}"), numpy_helper.from_array(b, f"b{i}")]
        y = f"z{i}"
        nodes.append(helper.make_node("Gemm", [x, f"W{i}", f"b{i}"], [y], transB=1))
        if i < len(layers) - 1:
            nodes.append(helper.make_node("Relu", [y], [f"h{i}"]))
            x = f"h{i}"
        else:
            nodes.append(helper.make_node("Softmax", [y], ["probabilities"], axis=1))
            nodes.append(helper.make_node("Identity", [x], ["embedding"]))
    k = layers[-1][0].shape[0]
    graph = helper.make_graph(
        nodes,
        "hyperpalm_gesture_mlp",
        [
            helper.make_tensor_value_info(
                "features", TensorProto.FLOAT, ["N", layers[0][0].shape[1]]
            )
        ],
        [
            helper.make_tensor_value_info("probabilities", TensorProto.FLOAT, ["N", k]),
            helper.make_tensor_value_info(
                "embedding", TensorProto.FLOAT, ["N", layers[-1][0].shape[1]]
            ),
        ],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)])
    model.ir_version = 8
    model.producer_name = "hyperpalm_gesture.training"
    onnx.checker.check_model(model)
    return model


def export_layers(
    layers: list[tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]],
    out: Path,
    meta: dict[str, Any],
) -> None:
    """Write ``out`` (.onnx) and ``out.with_suffix('.json')`` (class order, settings)."""
    import onnx

    out.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(build_graph(layers), str(out))
    out.with_suffix(".json").write_text(json.dumps(meta, indent=2) + "\n")
