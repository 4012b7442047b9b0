"""Write ``hyperpalm_gesture/data_manifest.json``: every source, its files' SHA-256.

For maintainers:

    HYPERPALM_DATA=/path/to/data python -m hyperpalm_gesture.training.build_manifest

Reads the data folder's README for the 38 sources of ``keypoints/more`` (repository, commit,
licence, label mapping) and hashes every file the training and the report read. Run it only
when the data folder changes on purpose; ``hyperpalm data fetch`` verifies against it.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

from hyperpalm_gesture.data_fetch import MANIFEST, file_entry
from hyperpalm_gesture.training.data import data_root

UPSTREAM_CSV = "model/keypoint_classifier/keypoint.csv"  # the Kazuhito00 logger's path

# The four original folders: class index -> (original name, ours or "-" for unused).
ORIGINALS: list[dict[str, Any]] = [
    {
        "name": "kazuhito00",
        "repository": "Kazuhito00/hand-gesture-recognition-using-mediapipe",
        "commit": "17e9d61d2acda01378adff117ece010984b1afd9",
        "licence": "Apache-2.0",
        "labels": {"0": ["Open", "Open"], "1": ["Close", "Close"], "2": ["Pointer", "One"]},
    },
    {
        "name": "00sid",
        "repository": "00sid/hand_reg_car_control",
        "commit": "330ab23404c24abc9731f6965531d6e8774d59ab",
        "licence": "Apache-2.0",
        "labels": {
            "0": ["Stop", "Open"],
            "1": ["Gear 1", "One"],
            "2": ["Gear 2", "Two"],
            "3": ["Gear 3", "Three"],
            "4": ["Gear 4 (four fingers)", "None"],
        },
    },
    {
        "name": "anisherdev",
        "repository": "AnisHerdev/RockPaperScissor_AIML_Tkinter_CV",
        "commit": "ed008effd0e533bed88d4976f3b5afb1a75be782",
        "licence": "Apache-2.0",
        "labels": {"0": ["Paper", "Open"], "1": ["Rock", "Close"], "2": ["Scissor", "Two"]},
    },
    {
        "name": "shainaf",
        "repository": "Human-Robot-Interaction-Course-SP2425/ShainaF",
        "commit": "d9544a1d231593de4dcfed65aad4771769a728eb",
        "licence": "MIT",
        "labels": {
            "0": ["Open", "Open"],
            "1": ["Close", "Close"],
            "2": ["Pointer", "One"],
            "3": ["OK", "None"],
            "4": ["Peace", "Two"],
            "5": ["Love", "None"],
        },
    },
]
DIGITS = {
    "1": "One", "2": "Two", "3": "Three", "6": "Three", "5": "Open",
    "0": "None", "4": "None", "7": "None", "8": "None", "9": "None",
}  # fmt: skip
HAGRID = {
    "fist": "Close", "one": "One", "peace": "Two", "three": "Three",
    "three2": "Three", "palm": "Open", "stop": "Open", "*": "None",
}  # fmt: skip
ROW = re.compile(r"^\| (\S+\.csv) \| (\S+) @ (\w+) \| ([^|]+) \| ([^|]+) \| (\d+) \|$")
MAPPING = re.compile(r"(.+?) → (\w+) (\d+) \(")


def more_sources(root: Path) -> list[dict[str, Any]]:
    """One entry per row of the README's ``keypoints/more`` table."""
    out: list[dict[str, Any]] = []
    for line in (root / "README.md").read_text().splitlines():
        m = ROW.match(line.strip())
        if not m:
            continue
        file, repo, commit, licence, mapping, rows = m.groups()
        labels = {}
        for part in mapping.split(";"):
            mm = MAPPING.match(part.strip())
            if mm:
                labels[mm.group(1)] = [mm.group(2), int(mm.group(3))]
        path = f"gestures/keypoints/more/{file}"
        out.append(
            {
                "name": repo,
                "kind": "keypoints-labelled",
                "repository": repo,
                "commit": commit,
                "upstream_path": UPSTREAM_CSV,
                "licence": licence.strip(),
                "labels": labels,
                "rows": int(rows),
                "derived": "rows copied unchanged, label mapped to ours; rows seen in another "
                "source dropped; at most 1,500 rows (random, seed 0)",
                "files": [file_entry(root, path)],
            }
        )
    return out


def build(root: Path) -> dict[str, Any]:
    sources: list[dict[str, Any]] = []
    for o in ORIGINALS:
        folder = f"gestures/keypoints/{o['name']}"
        sources.append(
            {
                **o,
                "kind": "keypoints-indexed",
                "upstream_path": UPSTREAM_CSV,
                "derived": "copied unchanged",
                "commit_note": "commit of the copy in a public code index; shared data give none",
                "files": [
                    file_entry(root, f"{folder}/{f}")
                    for f in ("keypoint.csv", "keypoint_classifier_label.csv", "LICENSE")
                ],
            }
        )
    sources += more_sources(root)
    digits = root / "gestures/images/sign-language-digits"
    sources.append(
        {
            "name": "sign-language-digits",
            "kind": "photos",
            "repository": "ardamavi/Sign-Language-Digits-Dataset",
            "commit": None,
            "upstream_path": "Dataset/<digit>/*.JPG",
            "licence": "Apache-2.0",
            "labels": DIGITS,
            "derived": "copied unchanged; landmarks cached in data/photo_landmarks.csv",
            "files": [
                file_entry(root, p.relative_to(root).as_posix())
                for p in sorted(digits.rglob("*"))
                if p.is_file()
            ],
        }
    )
    hagrid = root / "gestures/images/hagrid-samples"
    sources.append(
        {
            "name": "hagrid",
            "kind": "photos",
            "repository": "hukenovs/hagrid",
            "via": "cj-mills/icevision-openvino-unity-tutorial",
            "commit": None,
            "upstream_path": "one sample photo per class",
            "licence": "HaGRID licence (a variant of CC BY-SA 4.0); attribute HaGRID",
            "labels": HAGRID,
            "derived": "copied unchanged; evaluation only",
            "files": [
                file_entry(root, p.relative_to(root).as_posix()) for p in sorted(hagrid.glob("*"))
            ],
        }
    )
    sources_readme = file_entry(root, "README.md")
    return {"format": 1, "readme": sources_readme, "sources": sources}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="hash the data folder into the manifest")
    parser.add_argument("--out", type=Path, default=MANIFEST)
    args = parser.parse_args(argv)
    manifest = build(data_root())
    args.out.write_text(json.dumps(manifest, indent=1, ensure_ascii=False) + "\n")
    n = sum(len(s["files"]) for s in manifest["sources"])
    print(f"{len(manifest['sources'])} sources, {n} files -> {args.out}")


if __name__ == "__main__":
    main()
