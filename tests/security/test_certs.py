"""Certificates and generated link configs, without opening Zenoh sessions."""

from __future__ import annotations

import ipaddress
import json
import shutil
from pathlib import Path

import pytest
import zenoh
from cryptography import x509
from cryptography.exceptions import InvalidSignature

from hyperpalm_runtime import manifest
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_runtime.zenoh_bus import zenoh_config
from hyperpalm_schemas import keys
from hyperpalm_tools.cli import main
from hyperpalm_tools.security.certs import common_name, write_cert_set
from hyperpalm_tools.security.link_config import access_control, control_keys


def _cert(path: Path) -> x509.Certificate:
    return x509.load_pem_x509_certificate(path.read_bytes())


def _config(path: Path) -> dict[str, object]:
    text = "\n".join(ln for ln in path.read_text().splitlines() if not ln.startswith("//"))
    data: dict[str, object] = json.loads(text)
    return data


@pytest.fixture
def certs_dir(tmp_path: Path) -> Path:
    d = tmp_path / "link"
    rc = main(
        [
            "certs",
            str(d),
            "--robot",
            "dog7",
            "--operator",
            "alice",
            "--robot-host",
            "jetson.local",
            "--robot-host",
            "10.0.0.7",
        ]
    )
    assert rc == 0
    return d


def test_identities_are_common_names_and_keys_are_private(certs_dir: Path) -> None:
    assert common_name(certs_dir / "robot.pem") == "dog7"
    assert common_name(certs_dir / "operator.pem") == "alice"
    assert common_name(certs_dir / "observer.pem") == "observer"
    for key in certs_dir.glob("*.key"):
        assert key.stat().st_mode & 0o777 == 0o600, key


def test_robot_certificate_names_the_hosts_the_operator_dials(certs_dir: Path) -> None:
    san = (
        _cert(certs_dir / "robot.pem")
        .extensions.get_extension_for_class(x509.SubjectAlternativeName)
        .value
    )
    assert {"jetson.local", "localhost"} <= set(san.get_values_for_type(x509.DNSName))
    ips = set(san.get_values_for_type(x509.IPAddress))
    assert {ipaddress.ip_address("10.0.0.7"), ipaddress.ip_address("127.0.0.1")} <= ips


def test_leaves_are_signed_by_this_ca_only(certs_dir: Path, tmp_path: Path) -> None:
    ca = _cert(certs_dir / "ca.pem")
    other = _cert(write_cert_set(tmp_path / "other", "dog7").ca.cert)
    for role in ("robot", "operator", "observer"):
        leaf = _cert(certs_dir / f"{role}.pem")
        leaf.verify_directly_issued_by(ca)
        with pytest.raises((ValueError, InvalidSignature)):
            leaf.verify_directly_issued_by(other)


def test_an_existing_ca_is_not_replaced_without_force(certs_dir: Path) -> None:
    before = (certs_dir / "ca.pem").read_bytes()
    assert main(["certs", str(certs_dir)]) == 1
    assert (certs_dir / "ca.pem").read_bytes() == before
    assert main(["certs", str(certs_dir), "--force"]) == 0
    assert (certs_dir / "ca.pem").read_bytes() != before


def test_generated_configs_load_in_zenoh(certs_dir: Path) -> None:
    for role in ("robot", "operator", "observer"):
        zenoh.Config.from_file(str(certs_dir / f"{role}.json5"))


def test_robot_acl_names_the_operator_and_the_control_keys(certs_dir: Path) -> None:
    acl = _config(certs_dir / "robot.json5")["access_control"]
    assert isinstance(acl, dict)
    text = json.dumps(acl)
    assert '"alice"' in text
    assert acl["default_permission"] == "deny"
    assert keys.ESTOP.key("dog7") in text
    assert keys.BODY_COMMAND.key("dog7") in control_keys("dog7")
    assert keys.ESTOP.key("dog7") not in control_keys("dog7")


def test_robot_acl_sends_other_certificates_no_operator_key() -> None:
    """Whatever is added to the key table, a watcher's egress never covers an operator key."""
    robot = "dog7"
    acl = access_control(robot, "alice")
    to_watchers = [
        zenoh.KeyExpr(expr)
        for rule in acl["rules"]
        if rule["id"] != "trusted" and "egress" in rule["flows"]
        for expr in rule["key_exprs"]
        if not {"put", "delete", "reply", "liveliness_token"}.isdisjoint(rule["messages"])
    ]
    operator_services = [s.name for s in manifest.installed() if s.side == "operator"]
    operator_keys = [
        *(t.pattern(robot) for t in keys.TOPICS if t.side == "operator" and not t.params),
        *(keys.HEALTH.key(robot, service=s) for s in operator_services),
        *(keys.alive_key(robot, s) for s in operator_services),
        keys.modes_query_key(robot),
    ]
    assert to_watchers
    for key in operator_keys:
        assert not any(zenoh.KeyExpr(key).intersects(e) for e in to_watchers), key
    assert keys.JOINT_STATES.key(robot) in {str(e) for e in to_watchers}


def test_operator_dials_the_robot_host_over_tls(certs_dir: Path) -> None:
    conf = _config(certs_dir / "operator.json5")
    assert conf["connect"] == {"endpoints": ["tls/jetson.local:7448"]}
    assert conf["mode"] == "router"


def test_link_config_on_a_copied_directory_points_at_the_copy(
    certs_dir: Path, tmp_path: Path
) -> None:
    copy = tmp_path / "etc-hyperpalm"
    copy.mkdir()
    for name in ("ca.pem", "robot.pem", "robot.key", "operator.pem"):
        shutil.copy(certs_dir / name, copy / name)
    assert main(["link-config", "robot", "--certs", str(copy), "--port", "9448"]) == 0
    conf = _config(copy / "robot.json5")
    assert str(certs_dir) not in json.dumps(conf)
    assert "tls/0.0.0.0:9448" in json.dumps(conf["listen"])
    zenoh.Config.from_file(str(copy / "robot.json5"))


def test_configs_for_the_compose_routers_name_the_mounted_directory(tmp_path: Path) -> None:
    # The compose routers mount the certificate directory at /certs: the configs must name the
    # files there, and the rest of each config is the same as for a router on the host.
    d = tmp_path / "certs"
    assert main(["certs", str(d), "--robot-host", "jetson.local", "--mount", "/certs"]) == 0
    for role, ident in (("robot", "robot"), ("operator", "operator")):
        tls = _config(d / f"{role}.json5")["transport"]
        assert isinstance(tls, dict)
        files = set(tls["link"]["tls"].values()) - {True}
        assert files == {"/certs/ca.pem", f"/certs/{ident}.pem", f"/certs/{ident}.key"}, role
        assert (d / f"{ident}.pem").is_file() and (d / f"{ident}.key").is_file()
    robot = _config(d / "robot.json5")["listen"]
    assert robot == {"endpoints": ["tls/0.0.0.0:7448", "tcp/127.0.0.1:7447"]}
    operator = _config(d / "operator.json5")
    assert operator["listen"] == {"endpoints": ["tcp/127.0.0.1:7447"]}
    assert operator["connect"] == {"endpoints": ["tls/jetson.local:7448"]}


def test_a_config_file_keeps_its_mode_unless_settings_name_one(certs_dir: Path) -> None:
    robot_file = certs_dir / "robot.json5"
    kept = zenoh_config(RuntimeSettings(zenoh_config=robot_file))
    assert json.loads(kept.get_json("mode")) == "router"
    assert "tls/" in kept.get_json("listen/endpoints")
    forced = zenoh_config(RuntimeSettings(zenoh_config=robot_file, zenoh_mode="client"))
    assert json.loads(forced.get_json("mode")) == "client"


def test_a_robot_id_that_is_not_a_key_chunk_is_refused(tmp_path: Path) -> None:
    assert main(["certs", str(tmp_path / "bad"), "--robot", "hp1/**"]) == 2
    assert not (tmp_path / "bad" / "ca.key").exists()


def test_the_robot_acl_is_never_written_without_the_robot_side_manifests(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # A machine without the robot-side packages cannot name the robot's services: writing an
    # ACL anyway would hide their health from watchers, so it refuses.
    operator_only = tuple(m for m in manifest.installed() if m.side == "operator")
    monkeypatch.setattr(manifest, "installed", lambda: operator_only)
    with pytest.raises(RuntimeError, match="robot-side"):
        access_control("dog7", "alice")
