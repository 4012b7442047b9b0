"""The compose files and Dockerfiles, checked as far as possible without a Docker engine.

Each machine has its own base file (docker-compose.yml on the operator PC, docker-compose.robot.yml
on the Jetson) and the robot build adds overrides from docker/compose/. Every combination a robot
builder runs (``STACKS``) is resolved here the way compose resolves it, ``${VAR:-default}`` taking
its default; where Debian's docker-compose is installed (``make test-deps``, so in CI) it
validates every combination and must resolve the same environment.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import os
import pkgutil
import re
import shutil
import subprocess
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import yaml

from hyperpalm_runtime import manifest
from hyperpalm_runtime.router import PRIORITY as ROUTER_PRIORITY
from hyperpalm_runtime.settings import HyperpalmSettings, RuntimeSettings
from hyperpalm_tools import workspace
from hyperpalm_tools.cli import main as hyperpalm

ROOT = Path(__file__).resolve().parent.parent
OPERATOR = "docker-compose.yml"
ROBOT = "docker-compose.robot.yml"
OVERRIDES = ROOT / "docker" / "compose"
SERVO_BUILDS = ("pca9685", "feetech", "dynamixel")
STACKS: dict[str, tuple[str, ...]] = {
    "operator": (OPERATOR,),
    "operator-webcam": (OPERATOR, "docker/compose/operator-webcam.yml"),
    "robot-dry-run": (ROBOT,),
    **{f"robot-{b}": (ROBOT, f"docker/compose/{b}.yml") for b in SERVO_BUILDS},
    **{
        f"robot-{b}-camera-imu": (
            ROBOT,
            f"docker/compose/{b}.yml",
            "docker/compose/robot-camera.yml",
            "docker/compose/bno055.yml",
        )
        for b in SERVO_BUILDS
    },
}
LOCAL_ROUTER = '["tcp/127.0.0.1:7447"]'
_VAR = re.compile(r"\$\{(\w+)(?::-([^}]*))?\}")


# --- resolving a stack as compose does (for the subset of compose these files use) ----------


def _substitute(value: Any) -> Any:
    if isinstance(value, str):
        return _VAR.sub(lambda m: m[2] or "", value)  # the defaults, not this machine's env
    if isinstance(value, list):
        return [_substitute(v) for v in value]
    if isinstance(value, dict):
        return {k: _substitute(v) for k, v in value.items()}
    return value


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if key in ("environment", "ulimits") and key in out:
            out[key] = {**out[key], **value}
        elif key in ("devices", "volumes", "cap_add") and key in out:
            out[key] = out[key] + [v for v in value if v not in out[key]]
        else:
            out[key] = value
    return out


def _load(name: str) -> dict[str, Any]:
    data = yaml.safe_load((ROOT / name).read_text())
    assert isinstance(data, dict), name
    return data


def _resolved(files: tuple[str, ...]) -> dict[str, dict[str, Any]]:
    services: dict[str, dict[str, Any]] = {}
    for name in files:
        for svc, conf in (_load(name).get("services") or {}).items():
            env = {k: str(v) for k, v in (conf.get("environment") or {}).items()}
            conf = _substitute({**conf, "environment": env})
            services[svc] = _merge(services.get(svc, {}), conf)
    return services


def _stacks() -> Iterator[tuple[str, dict[str, dict[str, Any]]]]:
    for name, files in STACKS.items():
        yield name, _resolved(files)


# --- the settings each service reads ---------------------------------------------------------


def _settings_by_env_name() -> dict[str, list[type[HyperpalmSettings]]]:
    for mod in pkgutil.iter_modules():
        if mod.name.startswith("hyperpalm_") and importlib.util.find_spec(mod.name + ".settings"):
            importlib.import_module(mod.name + ".settings")
    owners: dict[str, list[type[HyperpalmSettings]]] = {}
    stack: list[type[HyperpalmSettings]] = [HyperpalmSettings]
    while stack:
        cls = stack.pop()
        stack.extend(cls.__subclasses__())
        prefix = str(cls.model_config.get("env_prefix", ""))
        for f in cls.model_fields:
            owners.setdefault((prefix + f).upper(), []).append(cls)
    return owners


@contextmanager
def _only_env(env: Mapping[str, str]) -> Iterator[None]:
    """The process environment with no HYPERPALM_* variable but ``env``'s, as in a container."""
    saved = dict(os.environ)
    try:
        for var in [v for v in os.environ if v.startswith("HYPERPALM_")]:
            del os.environ[var]
        os.environ.update(env)
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


def _settings_errors(services: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Load every service's settings model (and the shared runtime one) with exactly the
    environment compose gives its container; one line per service that rejects it."""
    by_name = {m.name: m for m in manifest.installed()}
    errors = []
    for name, svc in services.items():
        if name not in by_name:
            continue
        with _only_env(svc.get("environment", {})):
            for cls in (RuntimeSettings, by_name[name].settings_class()):
                try:
                    cls()
                except ValueError as exc:
                    first = str(exc).splitlines()
                    errors.append(f"{name}: {cls.__name__}: {' '.join(first[:3])}")
    return errors


# --- the tests -------------------------------------------------------------------------------


def test_every_override_is_in_a_documented_stack() -> None:
    used = {f for files in STACKS.values() for f in files}
    assert {f"docker/compose/{p.name}" for p in OVERRIDES.glob("*.yml")} <= used
    readme = (ROOT / "README.md").read_text()
    for path in used:
        assert path in readme, f"the README's deployment section does not mention {path}"


def test_compose_runs_every_service_on_the_side_its_manifest_names() -> None:
    manifests = manifest.installed()
    everything_on = {"operator": STACKS["operator"], "robot": STACKS["robot-feetech-camera-imu"]}
    for side, files in everything_on.items():
        services = _resolved(files)
        expected = [m for m in manifests if m.side == side]
        assert set(services) - {"router"} == {m.name for m in expected}, side
        image = "robot" if side == "robot" else "operator"
        for m in expected:
            svc = services[m.name]
            assert svc["command"] == ["python", "-m", m.module], m.name
            assert svc.get("ipc") == "host", f"{m.name}: shared memory needs ipc: host"
            assert svc["build"]["dockerfile"] == f"docker/{image}.Dockerfile", m.name
            assert svc.get("depends_on") == ["router"], f"{m.name}: joins this machine's router"


def test_each_image_installs_its_side_of_the_manifests_and_nothing_else() -> None:
    # The same set tests/test_slim_install.py installs for the robot: the side's services with
    # their manifests' extras and every workspace package they need; tools on the PC only.
    manifests = manifest.installed()
    robot = workspace.install_set(ROOT, "robot", manifests)
    operator = workspace.install_set(ROOT, "operator", manifests, also=("hyperpalm-tools",))
    for side, expected in (("robot", robot), ("operator", operator)):
        dockerfile = (ROOT / "docker" / f"{side}.Dockerfile").read_text()
        assert workspace.image_installs(dockerfile) == expected, side
        copied = {src.rstrip("/") for src in re.findall(r"^COPY\s+(\S+)\s+\S+", dockerfile, re.M)}
        assert {e.split("[")[0] for e in expected} <= copied, f"{side}: installs what it copies"
    assert "tools" not in robot and not any(e.startswith("services/camera") for e in robot)


def test_the_operator_image_can_open_a_realsense() -> None:
    # pyrealsense2 loads libusb at import; the udev rules are for the host (see the README).
    dockerfile = (ROOT / "docker" / "operator.Dockerfile").read_text()
    assert re.search(r"apt-get install[^&]*\blibusb-1\.0-0\b", dockerfile.replace("\\\n", " "))
    rules = ROOT / "docker" / "udev" / "99-realsense-libusb.rules"
    assert f"COPY {rules.relative_to(ROOT)} /etc/udev/rules.d/" in dockerfile
    ids = set(
        re.findall(r'ATTRS\{idVendor\}=="8086", ATTRS\{idProduct\}=="(\w{4})"', rules.read_text())
    )
    assert {"0b07", "0b3a"} <= ids, "the D435 and D435i"


def test_one_router_per_machine_on_the_generated_mutual_tls_config(tmp_path: Path) -> None:
    certs = tmp_path / "certs"
    assert (
        hyperpalm(["certs", str(certs), "--robot-host", "jetson.local", "--mount", "/certs"]) == 0
    )
    for role, files in (("operator", STACKS["operator"]), ("robot", STACKS["robot-dry-run"])):
        services = _resolved(files)
        router = services["router"]
        # the runtime's router in the machine's own image: the services' zenoh, and the command
        # tests/security/test_link.py and the fault rig run with the same generated configs
        assert router["build"]["dockerfile"] == f"docker/{role}.Dockerfile", role
        assert "./certs:/certs:ro" in router["volumes"], role
        config = f"/certs/{role}.json5"
        assert router["command"] == [
            "python", "-m", "hyperpalm_runtime.router", "--config", config,
            "--realtime", str(ROUTER_PRIORITY),
        ]  # fmt: skip
        # every message between two of the machine's services passes through it: it must not
        # be starved by ordinary work any more than the loops are
        assert "SYS_NICE" in router["cap_add"] and router["ulimits"]["rtprio"] >= 15, role
        assert (certs / f"{role}.json5").is_file()
        assert f'"/certs/{role}.key"' in (certs / f"{role}.json5").read_text()
        for name, svc in services.items():
            if name != "router":
                assert svc["environment"]["HYPERPALM_ZENOH_CONNECT"] == LOCAL_ROUTER, name


def test_every_entry_point_and_file_exists() -> None:
    for stack, services in _stacks():
        for name, svc in services.items():
            if "build" in svc:
                dockerfile = ROOT / svc["build"]["context"] / svc["build"]["dockerfile"]
                assert dockerfile.is_file(), f"{stack} {name}: {dockerfile} missing"
                for src in re.findall(r"^COPY\s+(\S+)\s+\S+", dockerfile.read_text(), re.M):
                    assert (ROOT / src).exists(), f"{dockerfile.name} copies missing {src}"
            cmd = svc.get("command", [])
            if cmd[:2] == ["python", "-m"]:
                module = cmd[2]
                target = module if "." in module else module + ".__main__"
                assert importlib.util.find_spec(target) is not None, f"{name}: no {target}"


def test_environment_names_match_the_settings() -> None:
    known = {"HYPERPALM_CONFIG"} | set(_settings_by_env_name())
    for stack, services in _stacks():
        for name, svc in services.items():
            for var in svc["environment"]:
                if var.startswith("HYPERPALM_"):
                    assert var in known, f"{stack} {name}: {var} is not a setting of any service"
    # the variables the files read from the host, besides the settings themselves
    host_only = {"HYPERPALM_CERTS", "HYPERPALM_CALIBRATION"} | {
        f"HYPERPALM_{k}_DEVICE" for k in ("CAMERA", "ROBOT_CAMERA")
    }
    for files in STACKS.values():
        for f in files:
            for var in _VAR.findall((ROOT / f).read_text()):
                assert var[0] in known | host_only, f"{f}: ${{{var[0]}}} is unknown"


def test_every_service_loads_its_settings_from_its_compose_environment() -> None:
    # A value the settings reject crash-loops the container only once it is deployed.
    for stack, services in _stacks():
        assert _settings_errors(services) == [], stack


def test_a_bad_value_in_a_compose_environment_is_caught() -> None:
    services = _resolved(STACKS["robot-pca9685-camera-imu"])
    for name, var, bad in (
        ("servo_bridge", "HYPERPALM_SERVO_BRIDGE_DRIVER", "pca9586"),
        ("robot_camera", "HYPERPALM_ROBOT_CAMERA_DRIVER", "usb"),
        ("servo_bridge", "HYPERPALM_SERVO_BRIDGE_I2C_ADDRESS", "0"),
        ("gait", "HYPERPALM_ZENOH_MODE", "routr"),
    ):
        broken = {**services, name: {**services[name]}}
        broken[name]["environment"] = {**services[name]["environment"], var: bad}
        errors = _settings_errors(broken)
        assert len(errors) == 1 and errors[0].startswith(f"{name}: "), (var, errors)


def test_the_camera_defaults_to_a_real_camera_not_auto() -> None:
    # auto falls back to the scripted demo hand when no camera opens; a deployment must name
    # its camera, so a missing one fails loudly instead of driving the robot from a script.
    assert _resolved(STACKS["operator"])["camera"]["environment"]["HYPERPALM_CAMERA_DRIVER"] == (
        "realsense"
    )
    webcam = _resolved(STACKS["operator-webcam"])["camera"]
    assert webcam["environment"]["HYPERPALM_CAMERA_DRIVER"] == "webcam"
    assert "/dev/video0:/dev/video0" in webcam["devices"]


def test_devices_are_mapped_only_by_the_override_that_needs_them() -> None:
    # Docker refuses to start a container whose device is absent on the host.
    for files in (STACKS["operator"], STACKS["robot-dry-run"]):
        for name, svc in _resolved(files).items():
            assert svc.get("devices", []) == (
                ["/dev/bus/usb:/dev/bus/usb"] if name == "camera" else []
            )
    assert (
        _resolved(STACKS["robot-dry-run"])["servo_bridge"]["environment"].get(
            "HYPERPALM_SERVO_BRIDGE_DRIVER", "dry-run"
        )
        == "dry-run"
    )
    wanted = {"pca9685": "/dev/i2c-1", "feetech": "/dev/ttyUSB0", "dynamixel": "/dev/ttyUSB0"}
    for build, device in wanted.items():
        bridge = _resolved(STACKS[f"robot-{build}"])["servo_bridge"]
        assert bridge["devices"] == [f"{device}:{device}"], build
        assert bridge["environment"]["HYPERPALM_SERVO_BRIDGE_DRIVER"] == build
        with_imu = _resolved(STACKS[f"robot-{build}-camera-imu"])
        assert "/dev/i2c-1:/dev/i2c-1" in with_imu["servo_bridge"]["devices"], build
        assert with_imu["robot_camera"]["devices"] == ["/dev/video0:/dev/video0"]


def test_each_servo_build_mounts_its_calibration_file_where_the_settings_name_it() -> None:
    for build in SERVO_BUILDS:
        bridge = _resolved(STACKS[f"robot-{build}"])["servo_bridge"]
        target = bridge["environment"]["HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE"]
        (mount,) = [v for v in bridge["volumes"] if isinstance(v, dict)]
        assert mount == {
            "type": "bind",
            "source": f"./calibration/{build}.toml",
            "target": target,
            "read_only": True,
        }, build


@pytest.mark.skipif(shutil.which("docker-compose") is None, reason="docker-compose CLI missing")
@pytest.mark.parametrize("stack", sorted(STACKS))
def test_docker_compose_validates_and_resolves_the_same_environment(stack: str) -> None:
    args = [a for f in STACKS[stack] for a in ("-f", str(ROOT / f))]
    env = {k: v for k, v in os.environ.items() if not k.startswith("HYPERPALM_")}
    result = subprocess.run(
        ["docker-compose", "--project-directory", str(ROOT), *args, "config"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=60,
    )
    assert result.returncode == 0, result.stderr
    theirs = yaml.safe_load(result.stdout)["services"]
    ours = _resolved(STACKS[stack])
    assert set(theirs) == set(ours)
    for name, svc in theirs.items():
        assert {k: str(v) for k, v in (svc.get("environment") or {}).items()} == (
            ours[name]["environment"]
        ), f"{stack} {name}"
        assert sorted(svc.get("devices", [])) == sorted(ours[name].get("devices", [])), name
    assert _settings_errors(theirs) == []


def test_the_real_time_loops_may_raise_their_priority() -> None:
    services = {**_resolved(STACKS["operator"]), **_resolved(STACKS["robot-dry-run"])}
    for name in ("camera", "pose", "modes", "gait", "servo_bridge"):
        assert "SYS_NICE" in services[name].get("cap_add", []), name
        assert int(services[name]["ulimits"]["rtprio"]) >= 20, name


def test_the_gesture_service_may_raise_its_ordinary_priority() -> None:
    # Its default nice -5 (MediaPipe preferred over the operator's browser) needs the cap.
    gesture = _resolved(STACKS["operator"])["gesture"]
    assert "SYS_NICE" in gesture.get("cap_add", [])
