"""``hyperpalm enrol``: record an operator's own gestures and fit a profile to them.

    hyperpalm enrol NAME [--seconds 10]        # live: camera and gesture services running
    hyperpalm enrol NAME --photos DIR          # playback: DIR/<Label>/*.jpg of one person

Each step asks for one shape (the five gestures, then twice "any other hand shape"),
gives the operator ``--settle`` seconds to form it, then records the hand's landmarks for
``--seconds``. Live, the landmarks come from the gesture service over the bus
(``keys.LANDMARKS``), and every prompt and its progress is published on ``keys.ENROL`` for
the console to show. With ``--photos`` the landmarker runs on the photos of each step's
folder instead (a folder missing for a step is skipped: that class keeps the base model's
behaviour). The samples and the fitted head go to ``profile.profile_path(NAME)``; the
gesture service uses them with ``HYPERPALM_GESTURE_PROFILE=NAME``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Protocol

import numpy as np
import numpy.typing as npt

from hyperpalm_gesture.profile import (
    Profile,
    augmented_samples,
    fit_head,
    model_digest,
    profile_path,
)
from hyperpalm_schemas.hand import GestureLabel as G

if TYPE_CHECKING:
    from hyperpalm_gesture.classifier import GestureClassifier
    from hyperpalm_runtime.bus import Bus

F64 = npt.NDArray[np.float64]
Progress = Callable[[float, int], None]
PromptState = Literal["get_ready", "recording", "fitting", "done", "failed"]
PHOTO_SUFFIXES = {".jpg", ".jpeg", ".png", ".bmp"}


class EnrolmentError(ValueError):
    """Nothing to fit a profile to."""


@dataclass(frozen=True)
class Step:
    label: G
    instruction: str


STEPS: tuple[Step, ...] = (
    Step(G.ONE, "One: index finger up, the others folded"),
    Step(G.TWO, "Two: index and middle finger up (a V)"),
    Step(G.THREE, "Three: index, middle and ring finger up"),
    Step(G.OPEN, "Open: open palm, fingers spread"),
    Step(G.CLOSE, "Close: a fist"),
    Step(G.NONE, "Other: thumb up, OK sign, four fingers... change the shape now and then"),
    Step(G.NONE, "Other: a relaxed or half-closed hand, turning it slowly"),
)


class LandmarkFeed(Protocol):
    """Where a step's hands come from."""

    def collect(self, step: Step, seconds: float, progress: Progress) -> list[F64]: ...


class BusFeed:
    """Hands the gesture service publishes on ``keys.LANDMARKS`` (live camera)."""

    def __init__(self, bus: Bus, settle_s: float = 2.0, poll_s: float = 0.05) -> None:
        from hyperpalm_schemas import keys

        self.fifo = bus.events(keys.LANDMARKS, maxlen=4096, wake=False)
        self.settle_s = settle_s
        self.poll_s = poll_s

    def collect(self, step: Step, seconds: float, progress: Progress) -> list[F64]:
        time.sleep(self.settle_s)
        self.fifo.drain()  # what came while the operator was still forming the shape
        got: list[F64] = []

        def take() -> None:
            for msg in self.fifo.drain():
                if msg.detected and msg.points_px is not None:
                    got.append(np.asarray(msg.points_px, dtype=np.float64))

        start = time.monotonic()
        while (elapsed := time.monotonic() - start) < seconds:
            take()
            progress(min(1.0, elapsed / seconds), len(got))
            time.sleep(self.poll_s)
        take()  # what arrived before the window closed
        progress(1.0, len(got))
        return got


class PhotoFeed:
    """A folder of one person's photos, ``<folder>/<Label>/*`` (the landmarker runs here)."""

    def __init__(self, folder: Path, task_path: Path | None = None, pad_to: int = 200) -> None:
        self.folder = folder
        self.task_path = task_path
        self.pad_to = pad_to
        self._used: set[G] = set()

    def photos(self, label: G) -> list[Path]:
        sub = self.folder / label.value
        if not sub.is_dir():
            return []
        return sorted(p for p in sub.iterdir() if p.suffix.lower() in PHOTO_SUFFIXES)

    def collect(self, step: Step, seconds: float, progress: Progress) -> list[F64]:
        import cv2

        from hyperpalm_gesture.landmarker import HandLandmarker, pad_border

        if step.label in self._used:  # a second None step: the photos were all used once
            progress(1.0, 0)
            return []
        self._used.add(step.label)
        paths = self.photos(step.label)
        got: list[F64] = []
        if not paths:
            progress(1.0, 0)
            return got
        with HandLandmarker(self.task_path, video=False) as landmarker:
            for i, path in enumerate(paths):
                image = cv2.imread(str(path))
                if image is not None:
                    padded, dx, dy = pad_border(np.asarray(image, dtype=np.uint8), self.pad_to)
                    hands = landmarker.detect(padded)
                    if hands:
                        pts = hands[0].points_px.copy()
                        pts[:, 0] -= dx
                        pts[:, 1] -= dy
                        got.append(pts)
                progress((i + 1) / len(paths), len(got))
        return got


def adapt(
    classifier: GestureClassifier, samples: dict[G, list[F64]], name: str, seed: int = 0
) -> Profile:
    """Fit the profile's head to the samples (numpy; the classifier's own base head)."""
    t0 = time.perf_counter()
    stacked = {k: np.stack(v) for k, v in samples.items() if v}
    if not stacked:
        raise EnrolmentError("no hand was recorded in any step")
    points, labels = augmented_samples(stacked, classifier.classes, seed)
    emb = classifier.embedding(classifier.features(points)).astype(np.float64)
    w0, b0 = classifier.base_head()
    weight, bias = fit_head(emb, labels, w0, b0)
    info = {
        "samples": {k.value: len(v) for k, v in stacked.items()},
        "fit_rows": len(labels),
        "fit_s": round(time.perf_counter() - t0, 3),
        "model": classifier.model_path.name,
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    return Profile(name, stacked, weight, bias, model_digest(classifier.model_path), info)


class Enrolment:
    """Runs the steps on a feed, tells the operator (stdout and ``keys.ENROL``), fits, saves."""

    def __init__(
        self,
        name: str,
        feed: LandmarkFeed,
        classifier: GestureClassifier,
        bus: Bus | None = None,
        seconds: float = 10.0,
        out: Any = sys.stdout,
    ) -> None:
        profile_path(name)  # a bad name fails before anything is recorded
        self.name, self.feed, self.classifier = name, feed, classifier
        self.bus, self.seconds, self.out = bus, seconds, out
        self.prompts: list[Any] = []

    def tell(
        self, step: int, label: G, text: str, state: PromptState, progress: float, n: int
    ) -> None:
        from hyperpalm_schemas import Header, keys, now_ns
        from hyperpalm_schemas.hand import EnrolPrompt

        msg = EnrolPrompt(
            header=Header(source="enrol", seq=len(self.prompts) + 1, stamp_ns=now_ns()),
            profile=self.name,
            step=step,
            steps=len(STEPS),
            label=label,
            instruction=text,
            state=state,
            progress=progress,
            samples=n,
        )
        self.prompts.append(msg)
        if self.bus is not None:
            self.bus.publish(keys.ENROL, msg)

    def run(self) -> tuple[Profile, Path]:
        samples: dict[G, list[F64]] = {}
        for i, step in enumerate(STEPS):
            print(f"[{i + 1}/{len(STEPS)}] {step.instruction}", file=self.out, flush=True)
            self.tell(i, step.label, step.instruction, "get_ready", 0.0, 0)
            last = [-1.0]

            def progress(
                frac: float, n: int, i: int = i, step: Step = step, last: list[float] = last
            ) -> None:
                if frac - last[0] >= 0.1 or frac >= 1.0:
                    last[0] = frac
                    self.tell(i, step.label, step.instruction, "recording", frac, n)
                    bar = "#" * round(20 * frac)
                    print(f"\r  [{bar:<20}] {n} hands", end="", file=self.out, flush=True)

            got = self.feed.collect(step, self.seconds, progress)
            print(file=self.out)
            samples.setdefault(step.label, []).extend(got)
        self.tell(len(STEPS) - 1, G.NONE, "fitting your profile", "fitting", 1.0, 0)
        try:
            profile = adapt(self.classifier, samples, self.name)
        except EnrolmentError as exc:
            self.tell(len(STEPS), G.NONE, str(exc)[:200], "failed", 1.0, 0)
            raise
        path = profile.save(profile_path(self.name))
        total = sum(len(v) for v in samples.values())
        self.tell(len(STEPS), G.NONE, f"profile {self.name} saved", "done", 1.0, total)
        counts = ", ".join(f"{k} {v}" for k, v in profile.info["samples"].items())
        print(f"profile {self.name!r}: {counts}; fitted in {profile.info['fit_s']:.2f} s -> "
              f"{path}\nuse it: HYPERPALM_GESTURE_PROFILE={self.name}", file=self.out)  # fmt: skip
        return profile, path


def cmd_enrol(args: argparse.Namespace) -> int:
    from hyperpalm_gesture.classifier import GestureClassifier
    from hyperpalm_gesture.settings import GestureSettings

    settings = GestureSettings()
    classifier = GestureClassifier(settings.model_path, settings.threshold, settings.threads)
    bus = None
    feed: LandmarkFeed
    if args.photos:
        feed = PhotoFeed(Path(args.photos), settings.task_path)
    else:
        from hyperpalm_runtime.settings import RuntimeSettings
        from hyperpalm_runtime.zenoh_bus import ZenohBus

        bus = ZenohBus(RuntimeSettings())
        feed = BusFeed(bus, settle_s=args.settle)
    try:
        Enrolment(args.name, feed, classifier, bus, args.seconds).run()
    except (EnrolmentError, ValueError) as exc:  # also a bad profile name
        print(f"enrolment failed: {exc}", file=sys.stderr)
        return 1
    finally:
        if bus is not None:
            bus.close()
    return 0


def add_parsers(sub: Any) -> None:
    """``hyperpalm enrol`` (registered by the CLI)."""
    p = sub.add_parser("enrol", help="record your own gestures and fit a gesture profile")
    p.add_argument("name", help="profile name (letters, digits, _ . -)")
    p.add_argument("--seconds", type=float, default=10.0, help="recording time per step")
    p.add_argument("--settle", type=float, default=2.0, help="time to form each shape first")
    p.add_argument("--photos", default=None, help="DIR/<Label>/*.jpg instead of the live camera")
    p.set_defaults(func=cmd_enrol)
