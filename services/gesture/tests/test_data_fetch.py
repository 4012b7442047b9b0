"""``hyperpalm data fetch/verify`` on local files and a loopback mirror, and the manifest."""

from __future__ import annotations

import functools
import http.server
import re
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from hyperpalm_gesture import data_fetch as df
from hyperpalm_tools import cli

FILES = {
    "README.md": b"# data\n",
    "gestures/keypoints/more/a__b.csv": b"label,x0\nOne,0.0\n",
    "gestures/images/x/1/IMG_1.JPG": bytes(range(256)) * 40,
}


def make_folder(root: Path) -> dict[str, Any]:
    for rel, data in FILES.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_bytes(data)
    entries = [df.file_entry(root, rel) for rel in FILES if rel != "README.md"]
    return {
        "format": 1,
        "readme": df.file_entry(root, "README.md"),
        "sources": [{"name": "a/b", "files": entries[:1]}, {"name": "x", "files": entries[1:]}],
    }


def test_fetch_from_a_folder_copies_and_verifies(tmp_path: Path) -> None:
    manifest = make_folder(tmp_path / "src")
    report = df.fetch(str(tmp_path / "src"), tmp_path / "dest", manifest)
    assert report.ok and report.fetched == 3 and report.kept == 0
    for rel, data in FILES.items():
        assert (tmp_path / "dest" / rel).read_bytes() == data
    assert df.verify(tmp_path / "dest", manifest) == []
    again = df.fetch(str(tmp_path / "src"), tmp_path / "dest", manifest)
    assert again.ok and again.fetched == 0 and again.kept == 3


def test_a_changed_source_file_is_refused(tmp_path: Path) -> None:
    manifest = make_folder(tmp_path / "src")
    (tmp_path / "src/gestures/keypoints/more/a__b.csv").write_bytes(b"label,x0\nTwo,0.0\n")
    report = df.fetch(str(tmp_path / "src"), tmp_path / "dest", manifest)
    assert not report.ok
    assert report.problems == ["SHA-256 mismatch at the source: gestures/keypoints/more/a__b.csv"]
    assert not (tmp_path / "dest/gestures/keypoints/more/a__b.csv").exists()
    assert list((tmp_path / "dest/gestures/keypoints/more").iterdir()) == []  # no temp left


def test_verify_names_missing_and_damaged_files(tmp_path: Path) -> None:
    manifest = make_folder(tmp_path)
    (tmp_path / "README.md").unlink()
    (tmp_path / "gestures/images/x/1/IMG_1.JPG").write_bytes(b"broken")
    assert sorted(df.verify(tmp_path, manifest)) == [
        "SHA-256 mismatch: gestures/images/x/1/IMG_1.JPG",
        "missing: README.md",
    ]


def test_a_damaged_copy_is_fetched_again(tmp_path: Path) -> None:
    manifest = make_folder(tmp_path / "src")
    df.fetch(str(tmp_path / "src"), tmp_path / "dest", manifest)
    (tmp_path / "dest/README.md").write_bytes(b"changed")
    report = df.fetch(str(tmp_path / "src"), tmp_path / "dest", manifest)
    assert report.ok and report.fetched == 1 and report.kept == 2


@pytest.fixture
def mirror(tmp_path: Path) -> Iterator[tuple[str, dict[str, Any]]]:
    manifest = make_folder(tmp_path / "www")
    handler = functools.partial(
        http.server.SimpleHTTPRequestHandler, directory=str(tmp_path / "www")
    )
    handler.log_message = lambda *a: None
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}", manifest
    server.shutdown()
    server.server_close()


def test_fetch_from_a_loopback_mirror(tmp_path: Path, mirror: tuple[str, Any]) -> None:
    url, manifest = mirror
    report = df.fetch(url, tmp_path / "dest", manifest)
    assert report.ok and report.fetched == 3
    assert df.verify(tmp_path / "dest", manifest) == []


def test_the_manifest_names_every_source() -> None:
    manifest = df.load_manifest()
    names = [s["name"] for s in manifest["sources"]]
    assert len(names) == len(set(names)) == 44
    for s in manifest["sources"]:
        assert s["repository"] and s["licence"] and s["labels"] and s["files"], s["name"]
        assert s["kind"] in {"keypoints-indexed", "keypoints-labelled", "photos"}
        for f in s["files"]:
            assert re.fullmatch(r"[0-9a-f]{64}", f["sha256"]) and f["bytes"] > 0
    more = [s for s in manifest["sources"] if s["kind"] == "keypoints-labelled"]
    assert len(more) == 38 and sum(s["rows"] for s in more) == 18392


def test_cli_fetch_and_verify(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    manifest = make_folder(tmp_path / "src")
    monkeypatch.setattr(df, "load_manifest", lambda path=df.MANIFEST: manifest)
    monkeypatch.setenv("HYPERPALM_DATA", str(tmp_path / "src"))
    assert cli.main(["data", "fetch", "--dest", str(tmp_path / "dest")]) == 0
    assert cli.main(["data", "verify", str(tmp_path / "dest")]) == 0
    (tmp_path / "dest/README.md").unlink()
    assert cli.main(["data", "verify", str(tmp_path / "dest")]) == 1
    monkeypatch.delenv("HYPERPALM_DATA")
    monkeypatch.setattr(df, "beside_repo", lambda: tmp_path / "nowhere")
    assert cli.main(["data", "fetch", "--dest", str(tmp_path / "d2")]) == 2  # no source


SAMPLE = Path(__file__).parent / "data"


def test_the_shipped_sample_comes_from_the_manifests_sources() -> None:
    # Runs in any clone: the photos are byte-for-byte manifest files, and every sampled
    # keypoint row names a manifest source.
    manifest = df.load_manifest()
    by_hash = {f["sha256"]: f for f in df.manifest_files(manifest)}
    photos = sorted((SAMPLE / "person").rglob("*.JPG"))
    assert len(photos) == 10
    for photo in photos:
        entry = by_hash.get(df.sha256_file(photo))
        assert entry is not None, f"{photo.name} is not a manifest file"
        assert entry["bytes"] == photo.stat().st_size
        assert entry["path"].endswith(photo.name.split("_", 1)[1]), (photo.name, entry["path"])
    repos = {src["repository"] for src in manifest["sources"]}
    rows = (SAMPLE / "keypoints_sample.csv").read_text().splitlines()[1:]
    assert len(rows) == 272 and {r.split(",", 1)[0] for r in rows} <= repos


def test_a_data_folder_is_checked_against_the_manifest_where_there_is_one() -> None:
    # The full data folder (HYPERPALM_DATA, or shared/data beside the clone, as in CI) must
    # match the manifest file for file. A clone without one has nothing to check, which
    # `hyperpalm data verify` reports as every file missing rather than as a pass.
    root = df.default_source()
    if root is not None and (Path(root) / "gestures").is_dir():
        assert df.verify(Path(root)) == []
    else:
        problems = df.verify(Path("/nonexistent-hyperpalm-data"))
        assert len(problems) == len(df.manifest_files(df.load_manifest()))
