"""Who may reach the console: the Host allow-list, page tokens and the loopback default."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from hyperpalm_console.access import PageTokens, allow_list, host_allowed
from hyperpalm_console.settings import ConsoleSettings

PORT = 8080
DEFAULT = allow_list((), "127.0.0.1")


@pytest.mark.parametrize(
    "host",
    ["127.0.0.1", "127.0.0.1:8080", "localhost", "LocalHost:8080", "[::1]", "[::1]:8080"],
)
def test_loopback_names_are_allowed_with_or_without_the_served_port(host: str) -> None:
    assert host_allowed([host], DEFAULT, PORT)


@pytest.mark.parametrize(
    "host",
    [
        "evil.example",  # a rebound name: its Origin matches it, so only the Host check stops it
        "evil.example:8080",
        "127.0.0.1:8081",  # another port: not this server's name
        "[::1]:1",
        "evil.example@127.0.0.1:8080",
        "127.0.0.1:8080/x",
        "::1",  # an IPv6 Host must be bracketed
        "127.000.000.001",
        "[::ffff:127.0.0.1]",
        "",
    ],
)
def test_any_other_host_is_refused(host: str) -> None:
    assert not host_allowed([host], DEFAULT, PORT)


def test_no_host_or_two_are_refused() -> None:
    assert not host_allowed([], DEFAULT, PORT)
    assert not host_allowed(["127.0.0.1", "evil.example"], DEFAULT, PORT)


def test_configured_names_are_allowed_and_nothing_more() -> None:
    allowed = allow_list(
        ConsoleSettings(allowed_hosts=["Console.LAN", "[FE80::1]"]).allowed_hosts, ""
    )
    assert host_allowed(["console.lan:8080"], allowed, PORT)
    assert host_allowed(["[fe80::1]:8080"], allowed, PORT)
    assert not host_allowed(["other.lan:8080"], allowed, PORT)
    assert not host_allowed(["192.168.1.50:8080"], allowed, PORT)  # the LAN IP is not listed


def test_a_loopback_bind_address_is_allowed_so_the_printed_url_opens() -> None:
    assert host_allowed(["127.0.0.2:8080"], allow_list((), "127.0.0.2"), PORT)
    assert not host_allowed(["192.168.1.50:8080"], allow_list((), "192.168.1.50"), PORT)


@pytest.mark.parametrize("entry", ["console.lan:8080", "http://console.lan", "a/b", "*", ""])
def test_allowed_hosts_entries_are_bare_names_or_addresses(entry: str) -> None:
    with pytest.raises(ValueError, match="not a host name"):
        ConsoleSettings(allowed_hosts=[entry])


def test_page_tokens_are_fresh_and_only_the_last_32_kept() -> None:
    tokens = PageTokens()
    first = tokens.issue()
    later = [tokens.issue() for _ in range(31)]
    assert first not in later and len(first) >= 32
    assert tokens.valid(first) and all(tokens.valid(t) for t in later)
    assert not tokens.valid("not-a-token") and not tokens.valid("") and not tokens.valid(None)
    tokens.issue()
    assert not tokens.valid(first) and tokens.valid(later[0])


@pytest.mark.parametrize("host", ["0.0.0.0", "::", "", "192.168.1.50", "console.lan"])
def test_a_non_loopback_host_needs_allow_remote(host: str) -> None:
    with pytest.raises(ValueError, match="allow_remote"):
        ConsoleSettings(host=host)
    assert ConsoleSettings(host=host, allow_remote=True).host == host


@pytest.mark.parametrize("host", ["127.0.0.1", "localhost", "::1", "127.0.0.2"])
def test_loopback_hosts_need_nothing(host: str) -> None:
    assert ConsoleSettings(host=host).host == host


def test_the_service_refuses_to_start_on_0000_with_one_line() -> None:
    env = {**os.environ, "HYPERPALM_CONSOLE_HOST": "0.0.0.0"}
    env.pop("HYPERPALM_CONSOLE_ALLOW_REMOTE", None)
    done = subprocess.run(
        [sys.executable, "-m", "hyperpalm_console"],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode != 0
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "'0.0.0.0' is not a loopback address" in lines[0], done.stderr
    assert "HyperPalm console:" not in done.stdout
