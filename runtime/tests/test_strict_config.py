"""Strict configuration, read by the settings loader itself: unknown names, files and values."""

from __future__ import annotations

from pathlib import Path

import pytest
from pydantic import Field, ValidationError

from hyperpalm_runtime.config_errors import ConfigError, as_config_error
from hyperpalm_runtime.settings import HyperpalmSettings, RuntimeSettings, text_list

SHARED = {
    # read across the codebase and the tests, by no one service's settings
    "HYPERPALM_DATA": "/somewhere",
    "HYPERPALM_HARDWARE": "1",
    "HYPERPALM_ARTIFACTS": "/tmp/artifacts",
    "HYPERPALM_HAND_TASK": "/tmp/hand.task",
    "HYPERPALM_CHROMIUM": "/usr/bin/chromium",
    "HYPERPALM_ROBOT": "hp3",
    "HYPERPALM_LOG_LEVEL": "DEBUG",
    "HYPERPALM_REALTIME": "false",
    "HYPERPALM_MAX_FUTURE_MS": "300",
    "HYPERPALM_ZENOH_MODE": "client",
    "HYPERPALM_ZENOH_MULTICAST": "false",
    # another service's own variables: not this one's to judge
    "HYPERPALM_GESTURE_PROFILE": "alice",
    "HYPERPALM_OTHER_SETTING": "1",
    "HYPERPALM_TOYBOX_COLOUR": "red",
}


class ToySettings(HyperpalmSettings):
    model_config = HyperpalmSettings.model_config | {"env_prefix": "HYPERPALM_TOY_"}
    toml_section = "toy"

    threshold: float = Field(default=0.5, ge=0.0, le=1.0)
    stability_frames: int = 3
    pair: tuple[float, float] | None = None
    names: list[str] = Field(default_factory=list)


@pytest.fixture(autouse=True)
def clean_env(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("HYPERPALM_CONFIG", raising=False)


def one_line(exc: BaseException) -> str:
    err = as_config_error(exc)
    assert err is not None, f"{exc!r} is not a configuration error"
    text = str(err)
    assert "\n" not in text
    return text


def test_shared_and_foreign_variables_are_left_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    for name, value in SHARED.items():
        monkeypatch.setenv(name, value)
    assert RuntimeSettings().robot == "hp3"
    assert ToySettings().threshold == 0.5


def test_an_unknown_service_variable_names_the_closest_one(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setenv("HYPERPALM_TOY_TRESHOLD", "0.7")
    with pytest.raises(ConfigError) as caught:
        ToySettings()
    text = one_line(caught.value)
    assert text.startswith("HYPERPALM_TOY_TRESHOLD: ")
    assert "did you mean HYPERPALM_TOY_THRESHOLD?" in text
    # the runtime's settings do not own HYPERPALM_TOY_*
    assert RuntimeSettings().robot == "hp1"


def test_an_unknown_variable_far_from_any_still_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_TOY_XYZZY", "1")
    with pytest.raises(ConfigError, match=r"HYPERPALM_TOY_XYZZY: no such toy setting$"):
        ToySettings()


def test_the_runtime_owns_the_zenoh_variables(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_ZENOH_CONECT", "tcp/127.0.0.1:7447")
    with pytest.raises(ConfigError, match="did you mean HYPERPALM_ZENOH_CONNECT"):
        RuntimeSettings()
    assert ToySettings().threshold == 0.5  # not the toy's to judge


@pytest.mark.parametrize(
    ("given", "endpoints"),
    [
        ("tcp/127.0.0.1:7447", ["tcp/127.0.0.1:7447"]),
        ("tcp/10.0.0.2:7447, tls/robot:7448", ["tcp/10.0.0.2:7447", "tls/robot:7448"]),
        ('["tcp/10.0.0.2:7447"]', ["tcp/10.0.0.2:7447"]),
        ("[]", []),
        ("", []),
    ],
)
def test_endpoint_lists_take_a_string_a_comma_list_or_json(
    monkeypatch: pytest.MonkeyPatch, given: str, endpoints: list[str]
) -> None:
    monkeypatch.setenv("HYPERPALM_ZENOH_CONNECT", given)
    monkeypatch.setenv("HYPERPALM_ZENOH_LISTEN", given)
    s = RuntimeSettings()
    assert s.zenoh_connect == endpoints and s.zenoh_listen == endpoints
    assert text_list(endpoints) == endpoints


def test_broken_json_endpoints_are_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_ZENOH_CONNECT", '["tcp/127.0.0.1:7447"')
    with pytest.raises(ValidationError) as caught:
        RuntimeSettings()
    assert one_line(caught.value).startswith('HYPERPALM_ZENOH_CONNECT=["tcp/127.0.0.1:7447": ')


def test_out_of_range_values_name_the_variable(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_TOY_THRESHOLD", "1.5")
    monkeypatch.setenv("HYPERPALM_HEALTH_PERIOD_S", "-1")
    with pytest.raises(ValidationError) as toy:
        ToySettings()
    assert one_line(toy.value) == (
        "HYPERPALM_TOY_THRESHOLD=1.5: Input should be less than or equal to 1"
    )
    with pytest.raises(ValidationError) as runtime:
        RuntimeSettings()
    assert one_line(runtime.value) == "HYPERPALM_HEALTH_PERIOD_S=-1: Input should be greater than 0"


def test_an_unparsable_value_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("HYPERPALM_TOY_PAIR", "1,2")  # a tuple wants JSON
    with pytest.raises(ValueError) as caught:
        ToySettings()
    assert one_line(caught.value) == "HYPERPALM_TOY_PAIR=1,2: Input should be a valid tuple"
    monkeypatch.setenv("HYPERPALM_TOY_NAMES", '["a",')  # not JSON: the source gives up
    with pytest.raises(ValueError) as broken:
        ToySettings()
    assert '"names"' in one_line(broken.value)


def test_toml_keys_are_checked_in_their_table(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    cfg = tmp_path / "hp.toml"
    cfg.write_text("[toy]\ntreshold = 0.7\n\n[runtime]\nrobot = 'hp9'\n\n[elsewhere]\nx = 1\n")
    monkeypatch.setenv("HYPERPALM_CONFIG", str(cfg))
    with pytest.raises(ConfigError) as caught:
        ToySettings()
    assert one_line(caught.value) == (
        f"[toy] treshold in {cfg}: no such setting; did you mean threshold?"
    )
    assert RuntimeSettings().robot == "hp9"  # [toy] and [elsewhere] are not its tables


def test_a_bad_toml_value_names_the_table_and_key(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    cfg = tmp_path / "hp.toml"
    cfg.write_text("[toy]\nthreshold = 2.0\n")
    monkeypatch.setenv("HYPERPALM_CONFIG", str(cfg))
    with pytest.raises(ValidationError) as caught:
        ToySettings()
    assert one_line(caught.value) == (
        f"[toy] threshold in {cfg}: Input should be less than or equal to 1"
    )
    monkeypatch.setenv("HYPERPALM_TOY_THRESHOLD", "0.25")  # the environment wins
    assert ToySettings().threshold == 0.25


def test_a_key_outside_any_table_is_an_error(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    cfg = tmp_path / "hp.toml"
    cfg.write_text("robot = 'hp2'\n[runtime]\n")
    monkeypatch.setenv("HYPERPALM_CONFIG", str(cfg))
    with pytest.raises(ConfigError, match="'robot' is outside any table"):
        RuntimeSettings()


def test_a_named_config_file_must_exist_and_parse(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    missing = tmp_path / "nope.toml"
    monkeypatch.setenv("HYPERPALM_CONFIG", str(missing))
    with pytest.raises(ConfigError) as caught:
        RuntimeSettings()
    assert one_line(caught.value) == f"HYPERPALM_CONFIG={missing}: no such file"
    broken = tmp_path / "broken.toml"
    broken.write_text("[runtime\nrobot = 1\n")
    monkeypatch.setenv("HYPERPALM_CONFIG", str(broken))
    with pytest.raises(ConfigError, match="not a readable TOML file"):
        RuntimeSettings()
    monkeypatch.setenv("HYPERPALM_CONFIG", "")  # empty: no file
    assert RuntimeSettings().robot == "hp1"


def test_other_errors_are_not_configuration_errors() -> None:
    assert as_config_error(ValueError("a bug")) is None
    with pytest.raises(ValidationError) as caught:
        from hyperpalm_schemas import Header

        Header.model_validate({"source": 5})
    assert as_config_error(caught.value) is None
