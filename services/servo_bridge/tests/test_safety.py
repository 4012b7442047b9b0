"""The safety chain with an injected clock: every layer, and the order they act in."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hyperpalm_schemas import JOINT_NAMES, Header, InputSource, JointTargets, SafetyLayer
from hyperpalm_servo_bridge.limits import robot_limits, sit_pose, stand_pose
from hyperpalm_servo_bridge.safety import Command, Phase, SafetyChain, SafetyConfig

LIM = robot_limits()
SIT = sit_pose()
STAND = stand_pose()
T0 = 1000.0
DT = 0.01


def config(**kw: Any) -> SafetyConfig:
    base: dict[str, Any] = {"max_speed_rps": 4.0, "ramp_s": 1.0}
    base.update(kw)
    return SafetyConfig(lower=LIM.lower, upper=LIM.upper, sit_pose=SIT, **base)


class Clock:
    """Drives the chain tick by tick; every target is stamped with the fake time."""

    def __init__(self, chain: SafetyChain, commander: str = "gait") -> None:
        self.chain, self.t, self.commander, self.seq = chain, T0, commander, 0

    def msg(
        self, q: np.ndarray, commander: str | None = None, stamp: float | None = None
    ) -> JointTargets:
        self.seq += 1
        header = Header(source="test", seq=self.seq, stamp_ns=int((stamp or self.t) * 1e9))
        return JointTargets(
            header=header, positions_rad=list(q), commander=commander or self.commander
        )

    def tick(self, q: np.ndarray | None = None, measured: np.ndarray | None = None) -> Command:
        if q is not None:
            self.chain.offer(self.t, self.msg(q))
        cmd = self.chain.step(self.t, measured)
        self.t += DT
        return cmd


def started(measured: np.ndarray = SIT, **kw: Any) -> tuple[SafetyChain, Clock]:
    """A chain that has ramped from ``measured`` to standing and is following targets."""
    chain = SafetyChain(config(**kw))
    clock = Clock(chain)
    for _ in range(int(chain.cfg.ramp_s / DT) + 60):
        clock.tick(STAND, measured)
    assert chain.phase == Phase.ACTIVE
    return chain, clock


def test_torque_stays_off_until_a_commander_appears() -> None:
    chain = SafetyChain(config())
    clock = Clock(chain)
    for _ in range(50):
        cmd = clock.tick(measured=SIT)
        assert not cmd.torque and cmd.positions is None
    assert chain.layer(clock.t)[0] == SafetyLayer.TORQUE_OFF


def test_startup_ramps_slowly_from_the_measured_pose() -> None:
    chain = SafetyChain(config(ramp_s=2.0, max_speed_rps=7.0))
    clock = Clock(chain)
    first = clock.tick(STAND, measured=SIT)
    assert first.torque and first.positions is not None
    np.testing.assert_allclose(first.positions, SIT)  # torque comes on where the legs already are
    assert chain.layer(clock.t)[0] == SafetyLayer.STARTUP_RAMP
    dist = [np.max(np.abs(first.positions - STAND))]
    for _ in range(150):
        cmd = clock.tick(STAND, measured=SIT)
        assert cmd.positions is not None
        dist.append(float(np.max(np.abs(cmd.positions - STAND))))
    assert all(b <= a + 1e-12 for a, b in itertools.pairwise(dist))
    # 1.5 s into a 2 s ramp: a quarter of the way left, so not yet at the target
    assert dist[-1] > 0.2 * dist[0]
    for _ in range(60):
        cmd = clock.tick(STAND, measured=SIT)
    assert chain.phase == Phase.ACTIVE
    np.testing.assert_allclose(cmd.positions, STAND)


def test_rejects_nan_inf_wrong_set_stale_and_replayed() -> None:
    chain, clock = started()
    good = chain.step(clock.t, None).positions
    before = chain.counters.rejected
    bad_values = [np.nan, np.inf, -np.inf]
    for v in bad_values:
        q = STAND.copy()
        q[4] = v
        # model_construct skips pydantic, as a buggy or hostile sender on another path might
        msg = JointTargets.model_construct(
            header=clock.msg(STAND).header,
            positions_rad=list(q),
            commander="gait",
            names=JOINT_NAMES,
        )
        assert not chain.offer(clock.t, msg)
    wrong = JointTargets.model_construct(
        header=clock.msg(STAND).header,
        positions_rad=list(STAND),
        commander="gait",
        names=tuple(reversed(JOINT_NAMES)),
    )
    assert not chain.offer(clock.t, wrong)
    short = JointTargets.model_construct(
        header=clock.msg(STAND).header,
        positions_rad=list(STAND[:11]),
        commander="gait",
        names=JOINT_NAMES,
    )
    assert not chain.offer(clock.t, short)
    junk = JointTargets.model_construct(
        header=clock.msg(STAND).header,
        positions_rad=["a"] * 12,
        commander="gait",
        names=JOINT_NAMES,
    )
    assert not chain.offer(clock.t, junk)
    assert not chain.offer(clock.t, clock.msg(STAND, stamp=clock.t - 2.0))  # stale
    replay = clock.msg(STAND)
    assert chain.offer(clock.t, replay)
    assert not chain.offer(clock.t, replay)  # same seq again
    assert chain.counters.rejected == before + 8
    assert chain.layer(clock.t)[0] == SafetyLayer.REJECT
    cmd = chain.step(clock.t + DT, None)
    assert cmd.positions is not None and np.all(np.isfinite(cmd.positions))
    np.testing.assert_allclose(cmd.positions, good)


def test_clamps_to_joint_limits() -> None:
    chain, clock = started()
    wild = STAND + np.array([5.0, -5.0, 5.0] * 4)
    for _ in range(300):
        cmd = clock.tick(np.clip(wild, -6.0, 6.0))
        assert cmd.positions is not None
        assert np.all(cmd.positions >= LIM.lower - 1e-12) and np.all(
            cmd.positions <= LIM.upper + 1e-12
        )
    np.testing.assert_allclose(cmd.positions, np.clip(wild, LIM.lower, LIM.upper))
    assert chain.counters.clamped >= 300
    assert chain.layer(clock.t)[0] == SafetyLayer.CLAMP


def test_rate_limit_per_joint_even_across_a_late_tick() -> None:
    chain, clock = started(max_speed_rps=3.0)
    target = STAND.copy()
    target[1] += 1.0
    prev = chain.step(clock.t, None).positions
    assert prev is not None
    for _ in range(10):
        cmd = clock.tick(target)
        assert cmd.positions is not None
        assert np.max(np.abs(cmd.positions - prev)) <= 3.0 * DT + 1e-9
        prev = cmd.positions
    assert chain.layer(clock.t)[0] == SafetyLayer.RATE_LIMIT
    clock.t += 0.08  # a tick 90 ms late may not buy a 0.27 rad jump
    cmd = clock.tick(target)
    assert cmd.positions is not None
    assert np.max(np.abs(cmd.positions - prev)) <= 3.0 * 0.05 + 1e-9


def test_watchdog_holds_then_sits_then_releases_torque() -> None:
    chain, clock = started(sit_speed_rps=0.5, sit_settle_s=0.3)
    last_target = clock.t - DT
    held = chain.step(clock.t, None).positions
    assert held is not None
    events: dict[str, float] = {}
    prev = held
    while clock.t < last_target + 10.0:
        cmd = clock.tick()
        layer = chain.layer(clock.t - DT)[0]
        events.setdefault(layer.value, clock.t - DT - last_target)
        if layer == SafetyLayer.WATCHDOG_HOLD:
            np.testing.assert_allclose(cmd.positions, held)
        if cmd.positions is not None:
            assert np.max(np.abs(cmd.positions - prev)) <= 0.5 * DT + 1e-9  # slowly
            prev = cmd.positions
        if not cmd.torque:
            break
    assert 0.1 < events["watchdog_hold"] <= 0.1 + DT + 1e-9
    assert 1.0 < events["watchdog_sit"] <= 1.0 + DT + 1e-9
    sit_time = float(np.max(np.abs(SIT - held))) / 0.5
    assert events["torque_off"] >= 1.0 + sit_time + 0.3
    assert events["torque_off"] <= 1.0 + sit_time + 0.3 + 2 * DT
    np.testing.assert_allclose(prev, SIT)
    assert chain.phase == Phase.OFF


def test_a_hold_during_the_startup_ramp_resumes_into_a_ramp_not_a_jump() -> None:
    """A commander that stalls mid stand-up (a restarted gait on a loaded machine) must not
    make the rest of the stand-up happen at the full rate limit when it resumes: that flipped
    the simulated robot onto its back."""
    chain = SafetyChain(config(ramp_s=2.0, max_speed_rps=7.0))
    clock = Clock(chain)
    for _ in range(100):  # half way up
        clock.tick(STAND, measured=SIT)
    assert chain.phase == Phase.RAMP
    for _ in range(30):  # the commander stalls for 0.3 s
        held = clock.tick(measured=SIT)
    assert chain.phase == Phase.HOLD and held.positions is not None
    steps, prev = [], held.positions
    for _ in range(60):
        cmd = clock.tick(STAND, measured=SIT)
        assert cmd.positions is not None
        steps.append(float(np.max(np.abs(cmd.positions - prev))))
        prev = cmd.positions
    assert chain.layer(clock.t)[0] == SafetyLayer.STARTUP_RAMP
    ramp_step = float(np.max(np.abs(STAND - held.positions))) / (chain.cfg.ramp_s / DT)
    assert max(steps) <= ramp_step * 1.01 + 1e-9  # the ramp's pace, far under 7 rad/s
    for _ in range(200):
        cmd = clock.tick(STAND, measured=SIT)
    assert chain.phase == Phase.ACTIVE
    np.testing.assert_allclose(cmd.positions, STAND)


def test_targets_resume_from_hold_and_from_sitting() -> None:
    chain, clock = started()
    for _ in range(30):
        clock.tick()
    assert chain.phase == Phase.HOLD
    clock.tick(STAND)
    assert chain.phase == Phase.ACTIVE
    for _ in range(120):
        clock.tick()
    assert chain.phase == Phase.SIT
    cmd = clock.tick(STAND)
    assert chain.phase == Phase.RAMP and cmd.torque  # back up slowly, not in one step


def test_estop_latches_and_only_a_confirmed_reset_clears_it() -> None:
    chain, clock = started()
    chain.estop(clock.t, "operator hit the button")
    for _ in range(100):
        cmd = clock.tick(STAND)
        assert not cmd.torque and cmd.positions is None
    assert chain.layer(clock.t)[0] == SafetyLayer.ESTOP
    assert not chain.reset(clock.t, confirm=False, latch_id=chain.latch_id)
    assert chain.estopped
    assert chain.reset(clock.t, confirm=True, latch_id=chain.latch_id, reason="checked")
    assert not chain.estopped
    cmd = clock.tick(measured=SIT)
    assert not cmd.torque  # a reset alone never moves anything
    cmd = clock.tick(STAND, measured=SIT)
    assert cmd.torque and chain.phase == Phase.RAMP
    np.testing.assert_allclose(cmd.positions, SIT)


def test_lease_one_commander_at_a_time() -> None:
    chain, clock = started()
    other = STAND + 0.1
    for _ in range(20):
        clock.tick(STAND)
        assert not chain.offer(clock.t, clock.msg(other, commander="console"))
    assert chain.lease_holder == "gait"
    assert chain.layer(clock.t)[0] == SafetyLayer.LEASE
    assert chain.counters.lease_refused == 20
    for _ in range(int(chain.cfg.lease_s / DT) + 2):  # gait goes quiet past the lease time
        clock.tick()
    assert chain.offer(clock.t, clock.msg(other, commander="console"))
    assert chain.lease_holder == "console"
    assert not chain.offer(clock.t, clock.msg(STAND, commander="gait"))
    cmd = chain.step(clock.t, None)
    assert chain.phase == Phase.RAMP  # a new commander starts with a ramp, never a jump
    np.testing.assert_allclose(cmd.positions, STAND)


def test_refuses_torque_when_the_measured_pose_is_implausible() -> None:
    chain = SafetyChain(config())
    clock = Clock(chain)
    crazy = SIT.copy()
    crazy[2] = 1.5  # knee far past its upper limit: a flipped direction in the calibration?
    for _ in range(20):
        assert not clock.tick(STAND, measured=crazy).torque
    assert "calibration" in chain.layer(clock.t)[1]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.lists(st.floats(-6.3, 6.3), min_size=12, max_size=12),
            st.sampled_from(["gait", "gait", "gait", "console", None]),
            st.floats(0.0, 0.2),
        ),
        min_size=1,
        max_size=80,
    )
)
def test_any_target_stream_stays_within_limits_and_speed(
    stream: list[tuple[list[float], str | None, float]],
) -> None:
    chain = SafetyChain(config(max_speed_rps=4.0))
    clock = Clock(chain)
    prev: np.ndarray | None = None
    prev_t = clock.t
    for q, commander, gap in stream:
        clock.t += gap
        if commander is not None:
            chain.offer(clock.t, clock.msg(np.array(q), commander=commander))
        cmd = chain.step(clock.t, SIT)
        if cmd.positions is not None:
            assert np.all(cmd.positions >= LIM.lower - 1e-9) and np.all(
                cmd.positions <= LIM.upper + 1e-9
            )
            if prev is not None:
                dt = min(clock.t - prev_t, 0.05)
                assert np.max(np.abs(cmd.positions - prev)) <= 4.0 * dt + 1e-9
        prev = cmd.positions
        prev_t = clock.t


def test_hold_can_settle_slowly_to_the_stance_instead() -> None:
    chain, clock = started(hold_pose=STAND, hold_settle_rps=0.5)
    mid_stride = STAND + np.array([0.0, 0.3, -0.4] * 4)
    for _ in range(200):
        clock.tick(mid_stride)
    for _ in range(12):
        clock.tick()
    assert chain.phase == Phase.HOLD
    prev = chain.step(clock.t, None).positions
    assert prev is not None
    for _ in range(80):
        cmd = clock.tick()
        assert cmd.positions is not None
        assert np.max(np.abs(cmd.positions - prev)) <= 0.5 * DT + 1e-9
        prev = cmd.positions
    np.testing.assert_allclose(prev, STAND)  # 0.4 rad at 0.5 rad/s: there within 0.8 s


def test_a_reset_clears_only_the_latch_it_names_so_a_replayed_reset_never_clears_a_later_one() -> (
    None
):
    chain, clock = started()
    chain.estop(clock.t, "first")
    first = chain.latch_id
    assert first and chain.reset(clock.t, confirm=True, latch_id=first)
    assert chain.latch_id == ""
    chain.estop(clock.t + 1.0, "second")
    assert chain.latch_id != first
    # The first reset replayed, whatever its stamp (the chain never looks at one): refused.
    assert not chain.reset(clock.t + 3.6e7, confirm=True, latch_id=first)
    assert not chain.reset(clock.t, confirm=True, latch_id="")
    assert chain.estopped and chain.counters.resets_refused == 2
    assert "reset refused" in chain.layer(clock.t)[1] or chain.estopped


@pytest.mark.parametrize("confirm", [1, 1.0, "true", "yes", [True]])
def test_only_the_boolean_true_confirms_a_reset(confirm: object) -> None:
    chain, clock = started()
    chain.estop(clock.t, "x")
    assert not chain.reset(clock.t, confirm=confirm, latch_id=chain.latch_id)
    assert chain.estopped


def test_torque_comes_on_only_after_the_goal_is_written_and_a_failure_turns_it_off() -> None:
    chain = SafetyChain(config())
    clock = Clock(chain)
    cmd = clock.tick(STAND, SIT)
    assert cmd.torque and cmd.enable  # first tick: write the goal, then enable
    chain.torque_result(clock.t, ok=False, problem="goal write: bus timeout")
    assert not chain.torque and chain.counters.torque_on_failed == 1
    cmd = clock.tick(STAND, SIT)
    assert cmd.enable  # tries again from the measured pose, never from a stale goal
    np.testing.assert_allclose(cmd.positions, SIT, atol=0.05)
    chain.torque_result(clock.t, ok=True)
    cmd = clock.tick(STAND, SIT)
    assert cmd.torque and not cmd.enable


def test_failures_on_consecutive_ticks_latch_the_estop() -> None:
    chain, clock = started(max_driver_faults=3)
    assert not chain.driver_tick(clock.t, "read: timeout")
    assert not chain.driver_tick(clock.t, "")  # a good tick in between starts the count over
    assert not chain.driver_tick(clock.t, "read: timeout")
    assert not chain.driver_tick(clock.t, "read: timeout")
    assert chain.driver_tick(clock.t, "read: timeout")
    assert chain.estopped and "read: timeout" in chain.layer(clock.t)[1]


def test_a_flooding_sender_never_takes_the_lease_while_its_holder_speaks() -> None:
    chain, clock = started()
    for i in range(500):
        # Each tick sees the holder's newest message and the flooder's: holder first.
        flood = clock.msg(STAND + 0.3, commander="flooder")
        holder = clock.msg(STAND)
        accepted = chain.offer_latest(clock.t, {"flooder": flood, "gait": holder})
        assert accepted is holder, i
        clock.tick()
    assert chain.lease_holder == "gait" and chain.counters.lease_refused == 500


def test_real_servos_refuse_targets_derived_from_a_synthetic_camera() -> None:
    chain = SafetyChain(config(refuse_synthetic=True))
    clock = Clock(chain)
    for source in (InputSource.SYNTHETIC, InputSource.UNKNOWN):
        msg = clock.msg(STAND).model_copy(update={"input_source": source})
        assert not chain.offer(clock.t, msg)
        assert "camera source" in chain.layer(clock.t)[1] or chain.counters.rejected
    for source in (InputSource.LIVE, InputSource.NONE):
        msg = clock.msg(STAND).model_copy(update={"input_source": source})
        assert chain.offer(clock.t, msg)
