"""The link certificates made by `hyperpalm certs`: present, in date, signed by the CA, and
each matching its private key."""

from __future__ import annotations

import datetime as dt
import json
import re
import stat
from pathlib import Path

from cryptography import x509
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization

from hyperpalm_tools.doctor import Finding, fail, ok, warn

EXPIRY_WARN_DAYS = 30
ROLES = ("robot", "operator", "observer")
_TLS_KEYS = {
    "root_ca_certificate": "ca",
    "listen_certificate": "cert",
    "connect_certificate": "cert",
    "listen_private_key": "key",
    "connect_private_key": "key",
}


def tls_files_in_config(path: Path) -> dict[str, list[Path]]:
    """The CA, certificate and key paths a zenoh JSON5 config (such as `hyperpalm certs`
    writes) names under transport/link/tls."""
    import zenoh

    tls = json.loads(zenoh.Config.from_file(str(path)).get_json("transport/link/tls"))
    files: dict[str, list[Path]] = {"ca": [], "cert": [], "key": []}
    for key, kind in _TLS_KEYS.items():
        if tls.get(key):
            files[kind].append(Path(tls[key]))
    return files


def tls_files_in_dir(directory: Path) -> dict[str, list[Path]]:
    return {
        "ca": [directory / "ca.pem"],
        "cert": [p for r in ROLES if (p := directory / f"{r}.pem").is_file()],
        "key": [p for r in ROLES if (p := directory / f"{r}.key").is_file()],
    }


def _load_cert(path: Path) -> x509.Certificate:
    return x509.load_pem_x509_certificate(path.read_bytes())


def _dates(name: str, cert: x509.Certificate, now: dt.datetime) -> Finding | None:
    if now < cert.not_valid_before_utc:
        return fail(
            "certificates",
            f"{name} is not valid before {cert.not_valid_before_utc:%Y-%m-%d}: check the clock",
        )
    left = cert.not_valid_after_utc - now
    if left.total_seconds() <= 0:
        return fail(
            "certificates",
            f"{name} expired on {cert.not_valid_after_utc:%Y-%m-%d}: "
            "make new ones with `hyperpalm certs --force`",
        )
    if left.days < EXPIRY_WARN_DAYS:
        return warn(
            "certificates",
            f"{name} expires in {left.days} days: renew with `hyperpalm certs --force`",
        )
    return None


def check_certificates(
    files: dict[str, list[Path]] | None, now: dt.datetime | None = None
) -> list[Finding]:
    """Each certificate in date (warn within EXPIRY_WARN_DAYS), signed by the CA; each key
    private (0600) and the pair of its certificate."""
    if not files or not any(files.values()):
        return [ok("certificates", "no TLS link configured here")]
    now = now or dt.datetime.now(dt.UTC)
    found: list[Finding] = []
    ca: x509.Certificate | None = None
    for path in files["ca"]:
        try:
            ca = _load_cert(path)
        except (OSError, ValueError) as exc:
            found.append(fail("certificates", f"CA {path}: {exc}"))
            continue
        if (f := _dates(f"CA {path}", ca, now)) is not None:
            found.append(f)
    certs: dict[str, x509.Certificate] = {}
    for path in files["cert"]:
        try:
            cert = certs[path.stem] = _load_cert(path)
        except (OSError, ValueError) as exc:
            found.append(fail("certificates", f"{path}: {exc}"))
            continue
        if (f := _dates(str(path), cert, now)) is not None:
            found.append(f)
        if ca is not None:
            try:
                cert.verify_directly_issued_by(ca)
            except (ValueError, TypeError, InvalidSignature):
                found.append(
                    fail(
                        "certificates",
                        f"{path} is not signed by the CA {files['ca'][0]}: "
                        "copy the whole set from one `hyperpalm certs` run",
                    )
                )
    for path in files["key"]:
        found.extend(_check_key(path, certs))
    if not found:
        names = ", ".join(p.name for p in files["ca"] + files["cert"])
        days = min(
            (c.not_valid_after_utc - now).days for c in [*certs.values(), *([ca] if ca else [])]
        )
        found.append(
            ok("certificates", f"{names} valid, signed by the CA; the first expires in {days} days")
        )
    return found


def _check_key(path: Path, certs: dict[str, x509.Certificate]) -> list[Finding]:
    try:
        key = serialization.load_pem_private_key(path.read_bytes(), password=None)
    except (OSError, ValueError, TypeError) as exc:
        return [fail("certificates", f"key {path}: {exc}")]
    found: list[Finding] = []
    if stat.S_IMODE(path.stat().st_mode) & 0o077:
        found.append(warn("certificates", f"key {path} is readable by others: chmod 600 {path}"))
    # the key's own certificate: same stem (robot.key, robot.pem), else the only one given
    stem = re.sub(r"\.key$", "", path.name)
    cert = certs.get(stem) or (next(iter(certs.values())) if len(certs) == 1 else None)
    pub = serialization.PublicFormat.SubjectPublicKeyInfo
    enc = serialization.Encoding.DER
    if cert is not None and cert.public_key().public_bytes(
        enc, pub
    ) != key.public_key().public_bytes(enc, pub):
        found.append(fail("certificates", f"key {path} does not match its certificate"))
    return found
