"""Extract MediaPipe world landmarks of the sign-language digit photos, once, into a dataset.

    .venv/bin/python services/pose/bench/extract_hands.py      # needs HYPERPALM_DATA, the bundle

Runs MediaPipe's HandLandmarker (the bundle ``make hand-model`` builds) offline in IMAGE mode on
every photo of ``$HYPERPALM_DATA/gestures/images/sign-language-digits`` (padded to 200x200, as
the data README advises) and writes ``hyperpalm_pose/sim/data/sign_digits.npz``: the world
landmarks in 0.1 mm (int16), handedness, digit and photo number. Attribution: that folder's
README and LICENSE (Apache-2.0, ardamavi/Sign-Language-Digits-Dataset).
"""

from __future__ import annotations

import argparse
import os
import re
from pathlib import Path

import cv2
import numpy as np

from hyperpalm_pose.sim.real_hands import DATASET

SOURCE = Path("gestures/images/sign-language-digits")


def default_task() -> Path:
    cache = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(cache) / "hyperpalm" / "hand_landmarker.task"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path(os.environ.get("HYPERPALM_DATA", "")))
    ap.add_argument("--task", type=Path, default=default_task())
    ap.add_argument("--out", type=Path, default=DATASET)
    args = ap.parse_args()
    import mediapipe as mp
    from mediapipe.tasks.python import BaseOptions, vision

    options = vision.HandLandmarkerOptions(
        base_options=BaseOptions(model_asset_path=str(args.task)),
        running_mode=vision.RunningMode.IMAGE,
        num_hands=1,
        min_hand_detection_confidence=0.5,
    )
    world, side, digit, photo = [], [], [], []
    photos = sorted((args.data / SOURCE).glob("*/*.JPG"))
    with vision.HandLandmarker.create_from_options(options) as landmarker:
        for path in photos:
            bgr = cv2.imread(str(path))
            if bgr is None:
                continue
            bgr = cv2.copyMakeBorder(bgr, 50, 50, 50, 50, cv2.BORDER_REPLICATE)
            rgb = np.ascontiguousarray(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
            res = landmarker.detect(mp.Image(image_format=mp.ImageFormat.SRGB, data=rgb))
            if not res.hand_world_landmarks:
                continue
            w = np.array([[p.x, p.y, p.z] for p in res.hand_world_landmarks[0]])
            world.append(np.round(w * 1e4).astype(np.int16))
            # MediaPipe names the side as if the image were mirrored (a selfie view).
            side.append(res.handedness[0][0].category_name == "Left")
            digit.append(int(path.parent.name))
            photo.append(int(re.sub(r"\D", "", path.stem)))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        args.out,
        world_1e4m=np.array(world),
        mp_left=np.array(side),
        digit=np.array(digit, dtype=np.int8),
        photo=np.array(photo, dtype=np.int16),
    )
    print(f"{len(world)} of {len(photos)} photos with a hand -> {args.out}")


if __name__ == "__main__":
    main()
