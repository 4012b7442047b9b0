"""Enrolment end to end: one person's photos played back, a profile fitted and saved, and
the gesture service using it; live enrolment over a bus with the real gesture service."""

from __future__ import annotations

import io
from pathlib import Path

import cv2
import numpy as np
import pytest

from hyperpalm_gesture import GestureClassifier
from hyperpalm_gesture.classifier import ProfileMismatchError
from hyperpalm_gesture.enrol import STEPS, BusFeed, Enrolment, PhotoFeed
from hyperpalm_gesture.profile import Profile, fit_head, profile_path
from hyperpalm_gesture.service import GestureService, ProfileMissingError
from hyperpalm_gesture.settings import GestureSettings
from hyperpalm_runtime.bus import MemoryBus
from hyperpalm_schemas import Header, decode, keys
from hyperpalm_schemas.camera import ColorFrame
from hyperpalm_schemas.hand import EnrolPrompt
from hyperpalm_schemas.hand import GestureLabel as G
from hyperpalm_tools import cli

PERSON = Path(__file__).resolve().parent / "data" / "person"


@pytest.fixture
def config_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path))
    return tmp_path


def person_photos() -> list[tuple[G, np.ndarray]]:
    out = []
    for folder in sorted(PERSON.iterdir()):
        if folder.is_dir():
            for path in sorted(folder.glob("*.JPG")):
                image = cv2.imread(str(path))
                assert image is not None
                out.append((G(folder.name), np.asarray(image, dtype=np.uint8)))
    return out


def frame(image: np.ndarray, seq: int) -> ColorFrame:
    h, w = image.shape[:2]
    header = Header(source="camera", seq=seq, stamp_ns=seq * 33_000_000)
    return ColorFrame(header=header, camera="test", encoding="bgr8", width=w, height=h, image=image)


def service_labels(svc: GestureService) -> list[tuple[G, G]]:
    """(true, raw label) for every photo of the person, each shown as one frame."""
    bus = svc.bus
    assert isinstance(bus, MemoryBus)
    out = []
    for seq, (label, image) in enumerate(person_photos(), start=1):
        bus.publish(keys.COLOR, frame(image, seq))
        svc.tick(0)
        out.append((label, bus.messages(keys.GESTURE)[-1].raw_label))
    return out


def test_enrol_from_photos_then_the_service_uses_the_profile(
    config_home: Path, task_path: Path
) -> None:
    assert cli.main(["enrol", "ana", "--photos", str(PERSON)]) == 0
    path = profile_path("ana")
    assert path.is_file() and path.is_relative_to(config_home)
    profile = Profile.load(path)
    assert {k: len(v) for k, v in profile.samples.items()} == {
        G.ONE: 1,
        G.TWO: 1,
        G.THREE: 2,
        G.OPEN: 1,
        G.NONE: 5,
    }  # fmt: skip  (no fist among these photos: Close keeps the base behaviour)
    assert profile.weight is not None and profile.info["fit_rows"] > 1000

    settings = dict(task_path=task_path, pad_to=200, stability_frames=1)
    base = GestureService(MemoryBus(), GestureSettings(**settings))
    mine = GestureService(MemoryBus(), GestureSettings(**settings, profile="ana"))
    try:
        before, after = service_labels(base), service_labels(mine)
        assert "profile ana" in mine.health()[1]
    finally:
        base.close()
        mine.close()
    right_before = sum(t == p for t, p in before)
    right_after = sum(t == p for t, p in after)
    assert right_after == len(after), after  # every enrolled shape of this person is read
    assert right_after >= right_before


def test_live_enrolment_over_the_bus(config_home: Path, task_path: Path) -> None:
    """The operator shows each prompted shape to the camera: the real gesture service turns
    the frames into landmarks on the bus, and the enrolment records them."""
    bus = MemoryBus()
    svc = GestureService(bus, GestureSettings(task_path=task_path, pad_to=200))
    photos: dict[G, list[np.ndarray]] = {}
    for label, image in person_photos():
        photos.setdefault(label, []).append(image)
    seq = [0]

    def operator(msg: EnrolPrompt) -> None:  # shows the asked-for shape on each prompt
        for image in photos.get(msg.label, []) if msg.state == "recording" else []:
            seq[0] += 1
            bus.publish(keys.COLOR, frame(image, seq[0]))
            svc.tick(0)

    bus.subscribe_raw(
        keys.ENROL.key(bus.robot), lambda key, raw: operator(decode(raw, EnrolPrompt))
    )
    prompts = bus.events(keys.ENROL, maxlen=1000, wake=False)
    out = io.StringIO()
    clf = GestureClassifier.load()
    feed = BusFeed(bus, settle_s=0.0, poll_s=0.01)
    try:
        profile, path = Enrolment("live", feed, clf, bus, seconds=0.3, out=out).run()
    finally:
        svc.close()
    assert path == profile_path("live") and path.is_file()
    assert set(profile.samples) == {G.ONE, G.TWO, G.THREE, G.OPEN, G.NONE}
    seen = prompts.drain()
    assert [m.state for m in seen][-2:] == ["fitting", "done"]
    assert {m.step for m in seen if m.state == "get_ready"} == set(range(len(STEPS)))
    assert all(m.profile == "live" for m in seen)
    assert "[1/7] One" in out.getvalue() and "HYPERPALM_GESTURE_PROFILE=live" in out.getvalue()


def test_photo_feed_skips_missing_classes(tmp_path: Path, task_path: Path) -> None:
    feed = PhotoFeed(tmp_path, task_path)
    progress: list[float] = []
    assert feed.collect(STEPS[4], 1.0, lambda f, n: progress.append(f)) == []
    assert progress == [1.0]


def test_enrolment_with_no_hand_fails_cleanly(config_home: Path, tmp_path: Path) -> None:
    assert cli.main(["enrol", "nobody", "--photos", str(tmp_path)]) == 1
    assert not profile_path("nobody").exists()


def test_profile_names_and_errors(config_home: Path, tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        profile_path("no spaces or !")
    assert profile_path(tmp_path / "p.npz") == tmp_path / "p.npz"
    with pytest.raises(ProfileMissingError):
        GestureService(MemoryBus(), GestureSettings(profile="ghost"))
    clf = GestureClassifier.load()
    other = Profile("x", {}, np.zeros((6, 2), np.float32), np.zeros(6, np.float32), "0" * 64)
    with pytest.raises(ProfileMismatchError):
        clf.use_profile(other)


def test_fit_head_moves_towards_the_samples_and_keeps_the_rest() -> None:
    rng = np.random.default_rng(0)
    w0 = np.eye(3, 4)
    b0 = np.zeros(3)
    # class 0's samples sit where the base head says class 1
    x = np.abs(rng.normal(0, 0.1, (50, 4))) + np.array([0, 3.0, 0, 0])
    w, b = fit_head(x, np.zeros(50, dtype=np.int64), w0, b0)
    assert ((x @ w.T + b).argmax(1) == 0).mean() > 0.95
    assert ((x @ w0.T + b0).argmax(1) == 1).all()
    probe = np.array([[0, 0, 3.0, 0]])  # class 2, never enrolled, keeps its answer
    assert (probe @ w.T + b).argmax() == 2
