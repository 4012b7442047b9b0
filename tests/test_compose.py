"""docker-compose.yml and the Dockerfiles, checked as far as possible without a Docker engine."""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import pkgutil
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
import yaml

from hyperpalm_runtime import manifest
from hyperpalm_runtime.settings import HyperpalmSettings
from hyperpalm_tools import workspace

ROOT = Path(__file__).resolve().parent.parent
COMPOSE = ROOT / "docker-compose.yml"


def _compose() -> dict[str, Any]:
    data = yaml.safe_load(COMPOSE.read_text())
    assert isinstance(data, dict)
    return data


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


def _settings_env_names() -> set[str]:
    return {"HYPERPALM_CONFIG"} | set(_settings_by_env_name())


def test_compose_runs_every_service_on_the_side_its_manifest_names() -> None:
    services = _compose()["services"]
    manifests = manifest.installed()
    assert set(services) - {"router"} == {m.name for m in manifests}
    for m in manifests:
        svc = services[m.name]
        assert ("robot" in svc.get("profiles", [])) == (m.side == "robot"), m.name
        assert svc["command"] == ["python", "-m", m.module], m.name
        assert svc.get("ipc") == "host", f"{m.name}: shared memory needs ipc: host"
        image = "robot" if m.side == "robot" else "operator"
        assert svc["build"]["dockerfile"] == f"docker/{image}.Dockerfile", m.name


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


def test_router_image_matches_the_zenoh_library() -> None:
    image = _compose()["services"]["router"]["image"]
    tag = image.split(":")[1]
    lib = importlib.metadata.version("eclipse-zenoh")
    assert image.startswith("eclipse/zenoh:") and tag.split(".")[0] == "1"
    assert tag.split(".")[:2] == lib.split(".")[:2], f"router {tag} vs library {lib}"


def test_every_entry_point_and_file_exists() -> None:
    services = _compose()["services"]
    for name, svc in services.items():
        if "build" in svc:
            dockerfile = ROOT / svc["build"]["context"] / svc["build"]["dockerfile"]
            assert dockerfile.is_file(), f"{name}: {dockerfile} missing"
            for src in re.findall(r"^COPY\s+(\S+)\s+\S+", dockerfile.read_text(), re.M):
                assert (ROOT / src).exists(), f"{dockerfile.name} copies missing {src}"
        cmd = svc.get("command", [])
        if cmd[:2] == ["python", "-m"]:
            module = cmd[2]
            target = module if "." in module else module + ".__main__"
            assert importlib.util.find_spec(target) is not None, f"{name}: no module {target}"


def test_environment_names_match_the_settings() -> None:
    known = _settings_env_names()
    for name, svc in _compose()["services"].items():
        for var in svc.get("environment", {}) or {}:
            if var.startswith("HYPERPALM_"):
                assert var in known, f"{name}: {var} is not a setting of any service"


def test_environment_defaults_are_valid_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    # A default the settings reject crash-loops the container only once it is deployed.
    owners = _settings_by_env_name()
    monkeypatch.delenv("HYPERPALM_CONFIG", raising=False)
    for name, svc in _compose()["services"].items():
        for var, value in (svc.get("environment", {}) or {}).items():
            default = re.fullmatch(r"\$\{(\w+):-(.*)\}", str(value))
            if not var.startswith("HYPERPALM_") or default is None:
                continue
            assert default[1] == var, f"{name}: {var} is overridden by {default[1]}"
            monkeypatch.setenv(var, default[2])
            for cls in owners.get(var, []):
                try:
                    cls()
                except ValueError as exc:
                    pytest.fail(f"{name}: {var} default {default[2]!r} rejected: {exc}")
            monkeypatch.delenv(var)


def test_the_camera_defaults_to_a_real_camera_not_auto() -> None:
    # auto falls back to the scripted demo hand when no camera opens; a deployment must name
    # its camera, so a missing one fails loudly instead of driving the robot from a script.
    env = _compose()["services"]["camera"]["environment"]
    assert env["HYPERPALM_CAMERA_DRIVER"] == "${HYPERPALM_CAMERA_DRIVER:-realsense}"


def test_devices_are_mapped_for_hardware() -> None:
    services = _compose()["services"]
    assert any("/dev/bus/usb" in d for d in services["camera"]["devices"])
    bridge = " ".join(services["servo_bridge"]["devices"])
    assert "/dev/ttyUSB0" in bridge and "/dev/i2c-1" in bridge


@pytest.mark.skipif(shutil.which("docker-compose") is None, reason="docker-compose CLI missing")
def test_docker_compose_validates_the_file() -> None:
    for args in ([], ["--profile", "robot"]):
        result = subprocess.run(
            ["docker-compose", "-f", str(COMPOSE), *args, "config", "-q"],
            capture_output=True,
            text=True,
            cwd=ROOT,
            timeout=60,
        )
        assert result.returncode == 0, result.stderr


def test_the_real_time_loops_may_raise_their_priority() -> None:
    services = _compose()["services"]
    for name in ("camera", "pose", "modes", "gait", "servo_bridge"):
        assert "SYS_NICE" in services[name].get("cap_add", []), name
        assert int(services[name]["ulimits"]["rtprio"]) >= 20, name
