"""Estimators by method name: each module registers its factory, imported on demand."""

from __future__ import annotations

import importlib
from collections.abc import Callable

from hyperpalm_pose.estimator import PoseEstimator

Factory = Callable[..., PoseEstimator]
"""Builds an estimator from keyword options (the robust estimator's switches and gains)."""

_MODULES: dict[str, str] = {
    "robust": "hyperpalm_pose.robust",
    "paper": "hyperpalm_pose.paper",
}
METHODS = tuple(_MODULES)
"""The known methods, the default first."""

_REGISTRY: dict[str, Factory] = {}


def register(method: str) -> Callable[[Factory], Factory]:
    """Decorator: make an estimator factory available under ``method``."""

    def add(factory: Factory) -> Factory:
        _REGISTRY[method] = factory
        return factory

    return add


def create_estimator(method: str = "robust", **options: float | bool) -> PoseEstimator:
    """The estimator for ``method``: "robust" (default) or "paper"."""
    if method not in _REGISTRY and method in _MODULES:
        importlib.import_module(_MODULES[method])
    try:
        factory = _REGISTRY[method]
    except KeyError:
        raise ValueError(f"unknown pose method {method!r}; choose one of {METHODS}") from None
    return factory(**options)
