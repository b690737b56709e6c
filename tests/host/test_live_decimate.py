"""The live window's incremental drawing shows exactly what a full redraw shows.

rfv.live.decimate.PeakDecimator reduces each complete bin of samples once; `decimate` computes
the same points from scratch. Here the two are compared point for point over streams fed in
random pieces, and the window's rendered plots after many incremental redraws are compared
pixel for pixel with a redraw from scratch of the same samples.
"""

from __future__ import annotations

import numpy as np
import pytest
import serial
from pyqtgraph.Qt import QtGui

from rfv.live import COLUMNS, PLOTS
from rfv.live.decimate import PeakDecimator, bin_size, decimate


def stream(n: int, rows: int = 4, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.0015, 0.0025, n))
    y = np.cumsum(rng.normal(size=(rows, n)), axis=1)
    y[:, rng.integers(0, n, 40)] += 50.0  # spikes the peak decimation must keep
    return t, y


def test_decimate_keeps_every_bins_extremes_at_its_first_and_last_time():
    t, y = stream(1000, rows=3)
    first, ds = 17, 10  # samples 17..1016; complete bins 20..29, ..., 1000..1009
    x, d = decimate(t, y, first, ds)
    a, e = 3, 993  # their offsets in t
    assert x.size == a + 2 * 99 + (1000 - e) == 208
    np.testing.assert_array_equal(x[:a], t[:a])  # the partial bins are drawn as they are
    np.testing.assert_array_equal(d[:, :a], y[:, :a])
    np.testing.assert_array_equal(x[-7:], t[e:])
    np.testing.assert_array_equal(d[:, -7:], y[:, e:])
    bins = y[:, a:e].reshape(3, 99, 10)
    pts = d[:, a:-7]
    np.testing.assert_array_equal(np.minimum(pts[:, 0::2], pts[:, 1::2]), bins.min(axis=2))
    np.testing.assert_array_equal(np.maximum(pts[:, 0::2], pts[:, 1::2]), bins.max(axis=2))
    np.testing.assert_array_equal(x[a:-7:2], t[a:e:10])
    np.testing.assert_array_equal(x[a + 1:-7:2], t[a + 9:e:10])
    assert d.max() == y.max() and d.min() == y.min()  # the spikes are drawn
    # the extreme nearer the bin's first sample comes first
    first_is_lo = np.abs(bins[:, :, 0] - bins.min(axis=2)) <= np.abs(bins[:, :, 0] - bins.max(axis=2))
    np.testing.assert_array_equal(pts[:, 0::2], np.where(first_is_lo, bins.min(axis=2), bins.max(axis=2)))
    assert 0 < first_is_lo.sum() < first_is_lo.size


def test_bin_size_keeps_its_value_while_the_count_wobbles():
    assert bin_size(5000, 200) == 25
    assert bin_size(5001, 200) == 26
    assert bin_size(5001, 200, 25) == 25  # one sample more does not re-bin everything
    assert bin_size(7000, 200, 25) == 35  # beyond 1.25 x: re-binned
    assert bin_size(150, 200) == 1


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_incremental_points_equal_a_full_decimation(seed):
    """Window of 4000 samples sliding over a stream fed in pieces of 1..60 samples, the plot
    width changing twice: after every piece the incremental points equal `decimate`'s, and
    each complete bin was reduced once per bin size."""
    t, y = stream(30000, seed=seed)
    rng = np.random.default_rng(seed)
    dec = PeakDecimator()
    end, updates, sizes = 4000, 0, set()
    while end < t.size:
        nbins = 200 if end < 12000 else (150 if end < 20000 else 320)
        first = max(0, end - 4000 - int(rng.integers(0, 3)))  # the window's edge wobbles
        x, d = dec.update(t[first:end], y[:, first:end], first, nbins)
        want_x, want_d = decimate(t[first:end], y[:, first:end], first, dec.ds)
        np.testing.assert_array_equal(x, want_x)
        np.testing.assert_array_equal(d, want_d)
        # two points per complete bin, the partial bins at both ends as they are
        assert x.size <= 2 * (end - first) // dec.ds + 2 * dec.ds
        sizes.add(dec.ds)
        updates += 1
        end += int(rng.integers(1, 61))
    assert sorted(sizes) == [13, 20, 27]
    # every complete bin once per bin size: about 30000 / ds each, not updates x 4000 / ds
    once = sum((stop - start) / ds
               for ds, start, stop in ((20, 0, 12000), (27, 8000, 20000), (13, 16000, 30000)))
    assert updates > 800
    assert abs(dec.bins_computed - once) <= 20  # the phases start and end within 60 samples
    assert dec.bins_computed * 50 < updates * (4000 // 27)  # reducing every update's window


@pytest.fixture
def window(qtbot):
    from rfv.live import LiveWindow
    port = serial.serial_for_url("loop://", timeout=0.02)
    w = LiveWindow(port, window_s=10.0, history_s=30.0, title="rfv live (decimation test)")
    qtbot.addWidget(w)
    w.show()
    w._timer.stop()  # this test redraws by hand
    yield w
    w.stop()


def samples(i0: int, n: int) -> np.ndarray:
    """Rows of the ring (len(COLUMNS) values each) for samples i0..i0+n-1 at 500 Hz."""
    i = np.arange(i0, i0 + n)
    t = i * 0.002
    rows = np.empty((n, len(COLUMNS)))
    rows[:, 0] = t
    for k in range(1, len(COLUMNS)):
        rows[:, k] = np.sin(t * (0.3 + 0.2 * k)) * k + 0.3 * np.sin(t * 37.0 * k)
    rows[:, COLUMNS.index("ins_fresh")] = i % 50 != 49
    rows[:, COLUMNS.index("wheel_contact")] = i % 1000 < 300
    rows[:, -1] = t + 100.0  # t_host
    return rows


def plot_pixels(w) -> np.ndarray:
    QtGui.QGuiApplication.processEvents()
    img = w.graphics.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    h, wd = img.height(), img.width()
    a = np.frombuffer(img.constBits(), dtype=np.uint8)[: h * img.bytesPerLine()]
    return a.reshape(h, img.bytesPerLine() // 4, 4)[:, :wd, :3].copy()


def test_window_after_many_redraws_equals_a_full_redraw(window, qtbot):
    w = window
    rng = np.random.default_rng(7)
    i = 0
    for n in [6000] + [int(k) for k in rng.integers(1, 40, 150)]:  # 150 redraws, 1..39 new samples
        w.ring.extend(samples(i, n))
        i += n
        w._redraw()
        QtGui.QGuiApplication.processEvents()
    incremental = {c: (cv.xData.copy(), cv.yData.copy()) for c, cv in w.curves.items()}
    before = plot_pixels(w)
    computed = w._decimator.bins_computed

    ds = w._decimator.ds
    w._decimator = type(w._decimator)()  # forget every bin: a full redraw from the ring
    w._decimator.ds = ds
    w._drawn_key = None
    w._redraw()
    after = plot_pixels(w)
    full = w._decimator.bins_computed
    for column, (x, y) in incremental.items():
        np.testing.assert_array_equal(w.curves[column].xData, x)
        np.testing.assert_array_equal(w.curves[column].yData, y)
    assert np.array_equal(before, after)
    # the comparison is not vacuous: the plots hold their curves, and the incremental redraws
    # reduced each bin once (a full redraw reduces the whole window's, ~200 bins, each time)
    theta1 = np.array([0xff, 0xb7, 0x4d])[::-1]  # BGR in the image
    assert np.count_nonzero(np.abs(after.astype(int) - theta1).max(axis=2) < 24) > 300
    # 10 s = 5001 samples in view: a full redraw reduces all their bins; the incremental ones
    # reduced the bins of the first window and then each new bin once (150 full redraws
    # would have reduced 150 x `full`)
    assert 5001 // ds - 1 <= full <= 5001 // ds
    assert computed <= (i - (6000 - 5001)) // ds + 1 < 2 * full
    x, _ = w.curve_data("sigma")
    assert x.size == 5001 and x[-1] == pytest.approx((i - 1) * 0.002)

    # one more sample changes the picture; a redraw without new samples changes nothing
    w.ring.extend(samples(i, 30))
    w._redraw()
    moved = plot_pixels(w)
    assert not np.array_equal(moved, after)
    w._redraw()
    assert np.array_equal(plot_pixels(w), moved)
    assert [s.title for s in PLOTS][0] == "σ yaw"
