"""A preview confirm releases a held command, so only the operator identity may send one: the
robot's access control drops a confirm from any other link certificate."""

from __future__ import annotations

import time

import pytest

from hyperpalm_runtime.testing import wait_for
from hyperpalm_schemas import keys
from hyperpalm_tools.security.loopback import LoopbackLink as Link
from hyperpalm_tools.security.loopback import send_routed

pytestmark = pytest.mark.integration
ROUTE_S = 10.0


def test_only_the_operator_can_confirm_a_preview(link: Link) -> None:
    key = keys.PREVIEW_CONFIRM.key(link.robot)
    observer = link.open_bus(link.peer_config("observer"))
    try:
        send_routed(observer, (keys.PREVIEW_CONFIRM, keys.ESTOP), "observer-confirm", ROUTE_S)
        estop = keys.ESTOP.key(link.robot)
        # The e-stop sent after it arrived, so the confirm had its chance and was dropped.
        assert wait_for(lambda: estop in link.received.keys_from("observer-confirm"), ROUTE_S)
        time.sleep(0.5)
        assert key not in link.received.keys_from("observer-confirm")
    finally:
        observer.close()
    operator = link.open_bus(link.peer_config("operator"))
    try:
        send_routed(operator, (keys.PREVIEW_CONFIRM,), "operator-confirm", ROUTE_S)
        assert wait_for(lambda: key in link.received.keys_from("operator-confirm"), ROUTE_S)
    finally:
        operator.close()
