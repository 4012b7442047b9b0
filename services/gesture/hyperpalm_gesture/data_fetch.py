"""Fetch and verify the gesture training data against the committed manifest.

    hyperpalm data fetch [--from DIR_OR_URL] [--dest DIR]
    hyperpalm data verify [DIR]

``hyperpalm_gesture/data_manifest.json`` names every source (repository, commit, upstream
path, licence, label mapping) and every file the training reads, with its SHA-256 and size.
``fetch`` copies each file from a local data folder (``--from``, default
``$HYPERPALM_DATA``) or downloads it from a mirror laid out like that folder
(``--from https://…/data``), verifies it, and writes it under ``--dest``. Files already
there with the right hash are kept. Nothing else downloads: the service never calls this.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import Any

MANIFEST = Path(__file__).resolve().parent / "data_manifest.json"
CHUNK = 1 << 20


def sha256_file(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        while block := f.read(CHUNK):
            digest.update(block)
    return digest.hexdigest()


def file_entry(root: Path, rel: str) -> dict[str, Any]:
    """A manifest file entry: path relative to the data folder, SHA-256, size."""
    path = root / rel
    return {"path": rel, "sha256": sha256_file(path), "bytes": path.stat().st_size}


def load_manifest(path: Path = MANIFEST) -> dict[str, Any]:
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def manifest_files(manifest: dict[str, Any]) -> list[dict[str, Any]]:
    files = [manifest["readme"]]
    for source in manifest["sources"]:
        files += source["files"]
    return files


def beside_repo() -> Path:
    """``<repo>/../shared/data``: where the project's data folder sits next to a clone."""
    return Path(__file__).resolve().parents[3].parent / "shared" / "data"


def default_source() -> str | None:
    """``$HYPERPALM_DATA``, else the shared data folder beside the clone if there is one."""
    env = os.environ.get("HYPERPALM_DATA")
    if env:
        return env
    return str(beside_repo()) if beside_repo().is_dir() else None


def default_dest() -> Path:
    """``$XDG_DATA_HOME/hyperpalm/data`` (``~/.local/share/hyperpalm/data``)."""
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "hyperpalm" / "data"


@dataclass
class FetchReport:
    fetched: int = 0
    kept: int = 0
    problems: list[str] | None = None

    @property
    def ok(self) -> bool:
        return not self.problems


def verify(root: Path, manifest: dict[str, Any] | None = None) -> list[str]:
    """Every manifest file under ``root`` with the right size and hash; returns the problems."""
    manifest = manifest or load_manifest()
    problems = []
    for entry in manifest_files(manifest):
        path = root / entry["path"]
        if not path.is_file():
            problems.append(f"missing: {entry['path']}")
        elif path.stat().st_size != entry["bytes"] or sha256_file(path) != entry["sha256"]:
            problems.append(f"SHA-256 mismatch: {entry['path']}")
    return problems


def _is_url(source: str) -> bool:
    return source.startswith(("http://", "https://", "file://"))


def _get(source: str, rel: str, out: Path) -> None:
    if _is_url(source):
        url = f"{source.rstrip('/')}/{rel}"
        with urllib.request.urlopen(url, timeout=60) as r, out.open("wb") as f:
            shutil.copyfileobj(r, f, CHUNK)
    else:
        shutil.copyfile(Path(source) / rel, out)


def fetch(source: str, dest: Path, manifest: dict[str, Any] | None = None) -> FetchReport:
    """Copy or download every manifest file from ``source`` to ``dest``, verified."""
    manifest = manifest or load_manifest()
    report = FetchReport(problems=[])
    assert report.problems is not None
    for entry in manifest_files(manifest):
        target = dest / entry["path"]
        if target.is_file() and sha256_file(target) == entry["sha256"]:
            report.kept += 1
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=".fetch-")
        os.close(fd)
        tmp = Path(tmp_name)
        try:
            _get(source, entry["path"], tmp)
            if sha256_file(tmp) != entry["sha256"]:
                report.problems.append(f"SHA-256 mismatch at the source: {entry['path']}")
                continue
            tmp.chmod(0o644)
            tmp.replace(target)
            report.fetched += 1
        except OSError as exc:
            report.problems.append(f"cannot get {entry['path']}: {exc}")
        finally:
            tmp.unlink(missing_ok=True)
    return report


def cmd_fetch(args: argparse.Namespace) -> int:
    source = args.source or default_source()
    if not source:
        print("no source: pass --from DIR_OR_URL or set HYPERPALM_DATA", file=sys.stderr)
        return 2
    dest = Path(args.dest) if args.dest else default_dest()
    if not _is_url(source) and Path(source).resolve() == dest.resolve():
        problems = verify(dest)
        report = FetchReport(kept=len(manifest_files(load_manifest())) - len(problems))
        report.problems = problems
    else:
        report = fetch(source, dest)
    for p in report.problems or []:
        print(p, file=sys.stderr)
    print(f"{report.fetched} fetched, {report.kept} already there, "
          f"{len(report.problems or [])} problems -> {dest}")  # fmt: skip
    return 0 if report.ok else 1


def cmd_verify(args: argparse.Namespace) -> int:
    root = Path(args.root or os.environ.get("HYPERPALM_DATA") or default_dest())
    problems = verify(root)
    for p in problems:
        print(p, file=sys.stderr)
    n = len(manifest_files(load_manifest()))
    print(f"{n - len(problems)} of {n} files verified in {root}")
    return 0 if not problems else 1


def add_parsers(sub: Any) -> None:
    """``hyperpalm data fetch|verify`` (registered by the CLI)."""
    data = sub.add_parser("data", help="fetch and verify the gesture training data")
    dsub = data.add_subparsers(dest="data_command", required=True)
    p = dsub.add_parser("fetch", help="copy or download every manifest file, verified")
    p.add_argument(
        "--from",
        dest="source",
        default=None,
        help="data folder or mirror URL (default $HYPERPALM_DATA, else ../shared/data)",
    )
    p.add_argument("--dest", default=None, help=f"default {default_dest()}")
    p.set_defaults(func=cmd_fetch)
    p = dsub.add_parser("verify", help="check a data folder against the manifest")
    p.add_argument("root", nargs="?", default=None)
    p.set_defaults(func=cmd_verify)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="hyperpalm")
    add_parsers(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
