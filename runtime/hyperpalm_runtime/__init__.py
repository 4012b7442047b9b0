"""HyperPalm service runtime: settings, the bus (Zenoh and in-memory), and the service loop."""

from hyperpalm_runtime.bus import Bus, MemoryBus, key_matches
from hyperpalm_runtime.channels import Fifo, Latest, LatestBySource
from hyperpalm_runtime.service import Service, ServiceRunner, run_service
from hyperpalm_runtime.settings import HyperpalmSettings, RuntimeSettings

__all__ = [
    "Bus",
    "Fifo",
    "HyperpalmSettings",
    "Latest",
    "LatestBySource",
    "MemoryBus",
    "RuntimeSettings",
    "Service",
    "ServiceRunner",
    "key_matches",
    "run_service",
]
