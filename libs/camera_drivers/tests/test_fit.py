"""Fitting foreign-sized images to the stream: aspect kept, depth aligned with colour."""

from __future__ import annotations

import numpy as np

from hyperpalm_camera_drivers.fitting import fit_color, fit_depth


def _box(image: np.ndarray) -> tuple[int, int, int, int]:
    ys, xs = np.nonzero(image)
    return int(xs.min()), int(xs.max()), int(ys.min()), int(ys.max())


def test_a_square_photo_stays_square_and_centred() -> None:
    photo = np.zeros((100, 100, 3), np.uint8)
    photo[40:60, 20:40] = 255  # a 20 x 20 square left of centre
    out = fit_color(photo, 640, 480)
    assert out.shape == (480, 640, 3)
    x0, x1, y0, y1 = _box(out[:, :, 0] > 127)
    assert abs((x1 - x0) - (y1 - y0)) <= 1, "square pixels: the square is not stretched"
    assert (x1 - x0 + 1) == 96  # 20 px at 4.8x
    assert 80 + 96 - 2 <= x0 <= 80 + 96 + 2, "centred: an 80 px border either side"


def test_depth_is_fitted_exactly_like_its_colour_image() -> None:
    color = np.zeros((300, 200, 3), np.uint8)
    depth = np.zeros((300, 200), np.uint16)
    color[100:120, 50:70] = 255
    depth[100:120, 50:70] = 700
    c = fit_color(color, 640, 480)
    d = fit_depth(depth, 640, 480)
    assert d.dtype == np.uint16 and d.shape == (480, 640)
    cx0, cx1, cy0, cy1 = _box(c[:, :, 0] > 127)
    dx0, dx1, dy0, dy1 = _box(d)
    assert max(abs(cx0 - dx0), abs(cx1 - dx1), abs(cy0 - dy0), abs(cy1 - dy1)) <= 1
    assert set(np.unique(d)) <= {0, 700}, "nearest neighbour: no invented depths"
    assert d[:, :100].max() == 0, "the border has no depth"


def test_frames_of_the_stream_size_are_untouched() -> None:
    frame = np.random.default_rng(0).integers(0, 255, (480, 640, 3), dtype=np.uint8)
    np.testing.assert_array_equal(fit_color(frame, 640, 480), frame)
    gray = np.zeros((480, 640), np.uint8)
    assert fit_color(gray, 640, 480).shape == (480, 640, 3)
