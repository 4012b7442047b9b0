"""``hyperpalm router``: the runtime's router (hyperpalm_runtime.router), here for the CLI."""

from hyperpalm_runtime.router import run_router

__all__ = ["run_router"]
