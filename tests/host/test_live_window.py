"""The live window under offscreen Qt (pytest-qt): the curves hold exactly the samples sent."""

from __future__ import annotations

import random

import numpy as np
import pytest
import serial
from pyqtgraph.Qt import QtCore

from hostframes import PERIOD, stream_bytes
from rfv.live import PLOTS, LiveWindow
from rfv.protocol.bulk import decode_bytes

PLOTTED = [c for spec in PLOTS for c, _, _ in spec.curves]


def assert_every_plot_draws_its_curves(w: LiveWindow) -> None:
    """In the rendered window, each plot's area holds pixels of each of its curves' colours."""
    from pyqtgraph.Qt import QtGui
    img = w.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    h, wd = img.height(), img.width()
    rgb = np.frombuffer(img.constBits(), dtype=np.uint8)[: h * img.bytesPerLine()]
    rgb = rgb.reshape(h, img.bytesPerLine() // 4, 4)[:, :wd, 2::-1].astype(int)  # BGRA->RGB
    for plot, spec in zip(w.plots, PLOTS):
        r = w.graphics.mapFromScene(plot.vb.sceneBoundingRect()).boundingRect()
        top_left = w.graphics.mapTo(w, r.topLeft())
        area = rgb[top_left.y():top_left.y() + r.height(), top_left.x():top_left.x() + r.width()]
        for column, _, colour in spec.curves:
            c = np.array([int(colour[k:k + 2], 16) for k in (1, 3, 5)])
            hits = np.count_nonzero(np.abs(area - c).max(axis=2) < 24)
            assert hits > 50, f"{spec.title}: curve {column} not drawn ({hits} pixels)"


def send(port, data: bytes, qtbot, piece: int = 3200) -> None:
    for k in range(0, len(data), piece):
        port.write(data[k:k + piece])
        qtbot.wait(1)


@pytest.fixture
def window(qtbot):
    port = serial.serial_for_url("loop://", timeout=0.02)
    w = LiveWindow(port, window_s=30.0, history_s=60.0, title="rfv live (test)")
    qtbot.addWidget(w)
    w.show()
    yield w, port
    w.stop()


def test_curves_hold_exactly_the_samples_sent(window, qtbot, output_dir):
    w, port = window
    data = stream_bytes(4000, status_every=500)  # 8 s: t_board wraps at 6.5536 s on the wire
    send(port, data, qtbot)
    qtbot.waitUntil(lambda: w.ring.count == 4000, timeout=20000)
    qtbot.wait(120)  # a few 30 Hz redraws
    want = decode_bytes(data).telemetry
    assert want["t_board"][-1] == pytest.approx(3999 * PERIOD)  # unwrapped
    assert sorted(PLOTTED) == sorted(["sigma", "alpha", "theta1", "theta2", "wx", "wy", "wz",
                                      "sigma_dot", "alpha_dot", "yF_dot", "sigma_dot_odom",
                                      "ins_fresh", "wheel_contact"])
    for column in PLOTTED:
        x, y = w.curve_data(column)
        np.testing.assert_array_equal(x, want["t_board"])
        np.testing.assert_array_equal(y, want[column].astype(float))
    assert "fw 1.2.3" in w.health.text() and "CRC failures 0" in w.health.text()
    assert "frames lost 0" in w.health.text()
    assert w.decoder.frames == 4008

    # what is drawn: at most two points (min, max) per horizontal pixel, the extremes kept
    drawn = w.curves["sigma"]
    width = int(w.plots[0].vb.width())
    assert len(drawn.yData) <= 3 * width
    assert drawn.yData.max() == want["sigma"].max()
    np.testing.assert_allclose(drawn.xData[-1] + w._x_offset, want["t_board"][-1], atol=0.05)
    assert abs(drawn.yData.min() - want["sigma"].min()) < 1e-12

    # rolling window: only the last second
    w.set_window(1.0)
    x, y = w.curve_data("sigma")
    keep = want["t_board"] >= want["t_board"][-1] - 1.0
    np.testing.assert_array_equal(x, want["t_board"][keep])
    np.testing.assert_array_equal(y, want["sigma"][keep])
    assert len(x) == 501
    w.set_window(8.0)

    # pause: ingest continues, the plots stay
    w.set_paused(True)
    more = stream_bytes(250, start=4000, seq=4008)  # 8 status frames were sent too
    send(port, more, qtbot)
    qtbot.waitUntil(lambda: w.ring.count == 4250, timeout=20000)
    qtbot.wait(120)
    x, _ = w.curve_data("alpha")
    assert x[-1] == want["t_board"][-1]
    assert "PAUSED" in w.health.text()
    w.set_paused(False)
    qtbot.wait(120)
    x, y = w.curve_data("alpha")
    assert x[-1] == pytest.approx(4249 * PERIOD)
    all_rows = decode_bytes(data + more).telemetry
    tail = all_rows["t_board"] >= all_rows["t_board"][-1] - 8.0
    np.testing.assert_array_equal(y, all_rows["alpha"][tail])

    # cursor readout: the mouse over the sigma plot at t = 6.0 s shows the sample there
    vb = w.plots[0].vb
    scene_pos = vb.mapViewToScene(QtCore.QPointF(6.0 - w._x_offset, 0.0))  # x: t - t_latest
    view_pos = w.graphics.mapFromScene(scene_pos)
    qtbot.mouseMove(w.graphics.viewport(), view_pos)
    qtbot.waitUntil(lambda: "t_board = " in w.readout.text(), timeout=5000)
    t_cursor = float(w.readout.text().split("t_board = ")[1].split(" s")[0])
    i = int(np.argmin(np.abs(all_rows["t_board"] - t_cursor)))
    assert abs(t_cursor - 6.0) < 0.05
    assert f"σ={all_rows['sigma'][i]:+.4f}" in w.readout.text()
    assert f"θ1={all_rows['theta1'][i]:+.4f}" in w.readout.text()

    png = w.save_screenshot(str(output_dir / "live_window.png"))
    assert_every_plot_draws_its_curves(w)
    assert (output_dir / "live_window.png").stat().st_size > 30000
    assert png.endswith("live_window.png")


def test_wrong_baud_is_shown_in_the_window(window, qtbot):
    w, port = window
    port.write(random.Random(9).randbytes(6000))
    qtbot.waitUntil(lambda: "no valid frames in" in w.health.text(), timeout=10000)
    assert "wrong baud rate? try --baud" in w.health.text()
    assert w.decoder.frames == 0


def test_zoom_while_running_draws_the_span_in_view_at_full_resolution(window, qtbot):
    """Zoomed in on the latest samples while running: every sample in view is drawn (fewer than
    the plot's bins of 2 pixels), not the whole window's bins of ~4000 / bins samples each."""
    w, port = window
    data = stream_bytes(4000)
    send(port, data, qtbot)
    qtbot.waitUntil(lambda: w.ring.count == 4000, timeout=20000)
    qtbot.wait(120)
    full = w.curves["sigma"]
    n_full = len(full.xData)
    assert n_full < 0.5 * 4000  # the whole window is reduced to the plot's width
    span = (int(w.plots[0].vb.width()) // 4) * PERIOD  # half the plot's bins of samples
    w.plots[0].setXRange(-span, 0.0, padding=0)
    qtbot.wait(120)
    want = decode_bytes(data).telemetry
    drawn = w.curves["sigma"]
    x = drawn.xData + w._x_offset
    t_end = want["t_board"][-1]
    in_view = want["t_board"] >= t_end - span - 1e-9
    seen = x >= t_end - span - 1e-9
    assert in_view.sum() > 20
    np.testing.assert_array_equal(x[seen], want["t_board"][in_view])
    np.testing.assert_array_equal(drawn.yData[seen], want["sigma"][in_view])
    t, _ = w.curve_data("sigma")
    assert t[0] <= t_end - span and t[-1] == t_end
    w.plots[0].setXRange(-w.window_s, 0.0, padding=0)  # back to the whole window: reduced again
    qtbot.wait(120)
    assert len(w.curves["sigma"].xData) == n_full


def test_window_cannot_be_narrower_than_its_plot_grid(window, qtbot):
    """Resized below the grid's minimum (axes and titles of three columns), the window keeps the
    grid whole instead of cutting off the right-hand column."""
    w, _ = window
    need = w.graphics.ci.minimumWidth()
    assert 600 < need < 1280
    w.resize(500, 400)
    qtbot.wait(50)
    assert w.graphics.viewport().width() >= need
    assert w.graphics.ci.geometry().width() <= w.graphics.viewport().width()
