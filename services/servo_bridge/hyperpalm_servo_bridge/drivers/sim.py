"""The "sim" driver: the robot in MuJoCo, stepped in real time, instead of servos.

Physics catches up with the wall clock on every call (no thread of its own). The camera renders
in a child process (``python -m hyperpalm_servo_bridge.drivers.sim``) that owns the GL context,
fed joint snapshots over a pipe. Not a thread: MuJoCo's render and pixel read-back hold the GIL
for their whole ~20 ms, so a render thread stalled the servo loop (tick lateness p99 6-12 ms
with the camera on, 1 ms off). ``mujoco`` is imported in ``open()``; the bridge imports this
module without it (servo_bridge ``sim`` extra).
"""

from __future__ import annotations

import contextlib
import logging
import os
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from hyperpalm_servo_bridge.drivers.base import BodyReading, ServoDriver, register

if TYPE_CHECKING:
    from hyperpalm_robot.sim import RobotSim

log = logging.getLogger("hyperpalm.servo_bridge.sim")


@register("sim")
class SimDriver(ServoDriver):
    """MuJoCo servos with stall torque and back-EMF speed limits, a true body pose, a camera.

    The robot starts standing, held in place: physics starts when torque is first enabled,
    as if a hand let go of it once the servos took the load. Torque off later lets it fall.
    """

    name = "sim"

    def __init__(
        self,
        realtime: bool = True,
        max_catchup_s: float = 0.5,
        camera_max_fps: float = 15.0,
        jpeg_quality: int = 80,
        clock: Callable[[], float] = time.monotonic,
        **_unused: object,
    ) -> None:
        """``camera_max_fps`` 0 turns the camera off (no GL context). ``max_catchup_s``: after a
        longer stall of the caller, physics skips ahead instead of replaying it all at once.
        Unknown keyword arguments (hardware options meant for other drivers) are ignored."""
        self.realtime = realtime
        self.clock = clock
        self.max_catchup_s = max_catchup_s
        self.camera_min_interval_s = 1.0 / camera_max_fps if camera_max_fps > 0 else 0.0
        self.jpeg_quality = jpeg_quality
        self.sim: RobotSim | None = None
        self.slipped_s = 0.0
        """Simulated time skipped because the caller fell more than max_catchup_s behind."""
        self._slip_logged = -1e9
        self._t0: float | None = None
        self._started = False
        self._jpeg: bytes | None = None
        self._requested_at = -1e9
        self._render_failed = False
        self._busy = False
        self._cam_lock = threading.Lock()
        self._frame_ready = threading.Event()
        self._cam_proc: subprocess.Popen[bytes] | None = None
        self._cam_reader: threading.Thread | None = None
        self._cam_ready = threading.Event()
        self._closing = False

    def open(self) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        from hyperpalm_robot.sim import RobotSim

        self.sim = RobotSim()
        self.sim.set_torque(False)
        log.info("sim driver: MuJoCo model loaded (MUJOCO_GL=%s)", os.environ["MUJOCO_GL"])
        if self.camera_min_interval_s > 0:
            self._cam_proc = subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "hyperpalm_servo_bridge.drivers.sim",
                    str(self.jpeg_quality),
                ],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
            )
            # The reader only blocks in os.read (GIL released): it costs the servo loop nothing.
            self._cam_reader = threading.Thread(
                target=self._read_frames, name="sim-camera-reader", daemon=True
            )
            self._cam_reader.start()
            if not self._cam_ready.wait(30.0):
                log.warning("sim camera: the GL context is taking long; frames come later")

    def _need(self) -> RobotSim:
        if self.sim is None:
            raise RuntimeError("sim driver not open")
        return self.sim

    def sync(self) -> None:
        """Step physics up to the wall clock (real-time mode); at most max_catchup_s at once."""
        sim = self._need()
        if not (self.realtime and self._started):
            return
        now = self.clock()
        if self._t0 is None:
            self._t0 = now - sim.time_s
        behind = (now - self._t0) - sim.time_s
        if behind > self.max_catchup_s:
            self.slipped_s += behind - self.max_catchup_s
            self._t0 += behind - self.max_catchup_s
            behind = self.max_catchup_s
            if now - self._slip_logged >= 5.0:
                self._slip_logged = now
                log.warning("sim fell behind the wall clock: %.2f s skipped so far", self.slipped_s)
        steps = int(behind / sim.timestep_s)
        if steps > 0:
            sim.step(steps)

    def advance(self, seconds: float) -> None:
        """Step simulated time explicitly (for realtime=False: tests, faster than real time)."""
        self._need().advance(seconds)

    def read_positions(self) -> np.ndarray | None:
        self.sync()
        return self._need().joint_positions()

    def read_velocities(self) -> np.ndarray | None:
        return self._need().joint_velocities()

    def read_efforts(self) -> np.ndarray | None:
        return self._need().joint_efforts()

    def write_positions(self, positions_rad: np.ndarray) -> None:
        self.sync()
        self._need().set_targets(np.asarray(positions_rad, dtype=float))

    def set_torque(self, enabled: bool) -> None:
        sim = self._need()
        self.sync()
        sim.set_torque(enabled)
        if enabled and not self._started:
            self._started = True
            self._t0 = self.clock() - sim.time_s

    def body(self) -> BodyReading | None:
        sim = self._need()
        p, q, v = sim.body_position(), sim.body_quaternion(), sim.body_velocity()
        return BodyReading(
            position_m=(float(p[0]), float(p[1]), float(p[2])),
            quaternion_wxyz=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            velocity_mps=(float(v[0]), float(v[1]), float(v[2])),
        )

    def camera_jpeg(self) -> bytes | None:
        """The newest front-camera JPEG (None until the first is ready); never blocks.

        Each call at least 1/camera_max_fps after the last request, with no render under way,
        sends the renderer the current joint state; the caller gets the frame on a later call.
        """
        proc = self._cam_proc
        if self._render_failed or proc is None or proc.stdin is None:
            return None
        now = self.clock()
        if not self._busy and now - self._requested_at >= self.camera_min_interval_s:
            self._requested_at = now
            qpos = np.ascontiguousarray(self._need().data.qpos, dtype="<f8")
            try:
                self._busy = True
                proc.stdin.write(struct.pack("<I", qpos.size) + qpos.tobytes())
                proc.stdin.flush()
            except OSError:
                self._camera_lost("the renderer process is gone")
        with self._cam_lock:
            return self._jpeg

    def wait_frame(self, timeout_s: float) -> bool:
        """Block until a requested frame is ready (for tests and scripts, not the servo loop)."""
        ok = self._frame_ready.wait(timeout_s)
        self._frame_ready.clear()
        return ok

    def _camera_lost(self, why: str) -> None:
        if not self._render_failed and not self._closing:
            log.error("sim camera: %s; the robot camera is off", why)
        self._render_failed = True
        self._cam_ready.set()
        self._frame_ready.set()

    def _read_frames(self) -> None:
        proc = self._cam_proc
        assert proc is not None and proc.stdout is not None
        out = proc.stdout
        while True:
            head = out.read(4)
            if len(head) < 4:
                self._camera_lost("no offscreen GL context, or the renderer exited")
                return
            (size,) = struct.unpack("<I", head)
            if size == 0:  # ready: the GL context is built
                self._cam_ready.set()
                continue
            jpeg = out.read(size)
            if len(jpeg) < size:
                self._camera_lost("the renderer exited mid-frame")
                return
            with self._cam_lock:
                self._jpeg = jpeg
            self._busy = False
            self._frame_ready.set()

    def child_pids(self) -> list[int]:
        proc = self._cam_proc
        return [proc.pid] if proc is not None and proc.poll() is None else []

    def close(self) -> None:
        self._closing = True
        proc = self._cam_proc
        if proc is not None:
            try:
                if proc.stdin is not None:
                    proc.stdin.close()  # EOF: the renderer exits
                proc.wait(2.0)
            except (OSError, subprocess.TimeoutExpired):
                proc.kill()
                proc.wait(2.0)
            self._cam_proc = None
        if self.sim is not None:
            self.sim.set_torque(False)
            self.sim.close()
            self.sim = None


def _render_frames(quality: int) -> None:
    """The renderer process: joint snapshots in on stdin, length-prefixed JPEGs out on stdout.

    A zero length says the GL context is ready. It runs at a lower priority (nice 10), so on a
    busy machine its CPU goes to the servo loop first.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")
    with contextlib.suppress(OSError):
        os.nice(10)
    # Frames go out on a private copy of stdout; anything a library prints goes to stderr.
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    import mujoco

    from hyperpalm_robot.mjcf import build_mjcf
    from hyperpalm_robot.sim import Camera, encode_jpeg

    model = mujoco.MjModel.from_xml_string(build_mjcf())
    camera = Camera(model, "front")
    inp = sys.stdin.buffer
    out.write(struct.pack("<I", 0))
    out.flush()
    try:
        while head := inp.read(4):
            (n,) = struct.unpack("<I", head)
            qpos = np.frombuffer(inp.read(8 * n), dtype="<f8")
            if qpos.size != model.nq:
                break
            jpeg = encode_jpeg(camera.render(qpos), quality)
            out.write(struct.pack("<I", len(jpeg)) + jpeg)
            out.flush()
    finally:
        camera.close()


if __name__ == "__main__":
    _render_frames(int(sys.argv[1]) if len(sys.argv) > 1 else 80)
