"""Latency and cost distributions as the benches and the services' own measurements report them."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np


def dist(values: Iterable[float]) -> dict[str, float]:
    """n, p50, p95, p99, mean and max of ``values`` (NaN for an empty set)."""
    a = np.asarray(list(values), dtype=np.float64)
    if a.size == 0:
        nan = float("nan")
        return {"n": 0, "p50": nan, "p95": nan, "p99": nan, "mean": nan, "max": nan}
    p50, p95, p99 = np.percentile(a, [50, 95, 99])
    return {
        "n": int(a.size),
        "p50": float(p50),
        "p95": float(p95),
        "p99": float(p99),
        "mean": float(a.mean()),
        "max": float(a.max()),
    }
