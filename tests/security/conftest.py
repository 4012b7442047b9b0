from __future__ import annotations

from collections.abc import Iterator

import pytest

from hyperpalm_tools.security.loopback import LoopbackLink, secure_loopback


@pytest.fixture(scope="module")
def link(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LoopbackLink]:
    """The robot's TLS router with its ACL, shared by a module's tests."""
    with secure_loopback(tmp_path_factory.mktemp("link")) as running:
        yield running
