"""The live telemetry window (pyqtgraph): what `rfv live`, `rfv replay` and `rfv demo` show.

A reader thread takes bytes from the source, decodes each read as one block with
rfv.protocol.block.BlockDecoder (frame by frame with rfv.protocol.stream.StreamDecoder when
recording, which writes every frame) and appends Telemetry samples to a preallocated ring buffer
(rfv.live.ring.SampleRing); a 30 Hz QTimer redraws the visible window from it. Nothing
per-sample happens on the GUI thread, so the window keeps up with 500 frames/s.
"""

from __future__ import annotations

import contextlib
import gc
import math
import signal
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
import pyqtgraph as pg
from pyqtgraph.Qt import QtCore, QtGui, QtWidgets

from rfv.errors import RfvError
from rfv.capture.link import LinkAccount, air_share
from rfv.capture.stream_table import TelemetryAccumulator
from rfv.live.curve import FastCurve, PlotLayer
from rfv.live.decimate import PeakDecimator, bin_size, decimate
from rfv.live.reference import REFERENCE_COLOUR, REFERENCE_CURVES, ReferenceTrack, on_board_clock
from rfv.live.ring import SampleRing
from rfv.protocol import generated
from rfv.protocol.block import BlockDecoder
from rfv.protocol.stream import StreamDecoder
from rfv.transport.wrong_baud import WRONG_BAUD_BYTES, wrong_baud_message

#: Ring buffer columns (SI units, radians): board time, then the plotted fields and flags.
COLUMNS = ["t_board", "sigma", "alpha", "theta1", "theta2", "wx", "wy", "wz", "sigma_dot",
           "alpha_dot", "yF_dot", "sigma_dot_odom", "ins_fresh", "wheel_contact", "t_host"]

_FLAG_BITS = generated.BITS["TelemetryFlags"]
_T_HOST = COLUMNS.index("t_host")  # the plotted columns are COLUMNS[1:_T_HOST]
_ROW = {c: k - 1 for k, c in enumerate(COLUMNS) if 0 < k < _T_HOST}  # column -> row drawn


@dataclass(frozen=True)
class PlotSpec:
    title: str
    unit: str
    curves: tuple[tuple[str, str, str], ...]  # (column, legend label, colour)


#: The plot grid, row by row (3 x 3). sigma_dot (Eq. 58) and sigma_dot_odom (Eq. 62) share a
#: plot: their difference is what the firmware's wheel-contact flag tests.
PLOTS = (
    PlotSpec("σ yaw", "rad", (("sigma", "σ", "#4fc3f7"),)),
    PlotSpec("α pitch", "rad", (("alpha", "α", "#81c784"),)),
    PlotSpec("ω<sub>IB</sub><sup>B</sup> body rates (INS)", "rad/s",
             (("wx", "ωx", "#e57373"), ("wy", "ωy", "#81c784"), ("wz", "ωz", "#64b5f6"))),
    PlotSpec("θ1 wheel 1", "rad", (("theta1", "θ1", "#ffb74d"),)),
    PlotSpec("θ2 wheel 2", "rad", (("theta2", "θ2", "#ba68c8"),)),
    PlotSpec("dσ/dt: INS (Eq. 58) vs odometry (Eq. 62)", "rad/s",
             (("sigma_dot", "dσ/dt", "#4fc3f7"), ("sigma_dot_odom", "dσ/dt odom", "#fff176"))),
    PlotSpec("dα/dt (Eq. 58)", "rad/s", (("alpha_dot", "dα/dt", "#81c784"),)),
    PlotSpec("dy<sub>F</sub>/dt forward speed (Eq. 61)", "m/s",
             (("yF_dot", "dyF/dt", "#f06292"),)),
    PlotSpec("INS fresh / wheel contact", "", (("ins_fresh", "INS fresh", "#aed581"),
                                              ("wheel_contact", "contact", "#4dd0e1"))),
)

#: Offset added to a flag curve so the two 0/1 traces of the flags plot do not overlap.
FLAG_OFFSET = {"ins_fresh": 0.0, "wheel_contact": 2.0}

#: Shortest time between two reads of a port [s] when not recording: about one redraw's worth
#: of frames per read halves the per-read cost of decoding and buffering (the port's driver
#: buffer holds it: 30 ms at 230400 baud is 690 bytes). Recording reads at once, so the host
#: receive times keep their resolution.
BATCH_S = 0.03

#: Initial window size [px]: a laptop screen's worth (the benchmark measures this size).
DEFAULT_SIZE = (1280, 800)


def _title_html(spec: PlotSpec) -> str:
    """The plot title; a plot of several curves names them in their colours (the legend:
    outside the view box, so it is not repainted under every frame)."""
    if len(spec.curves) < 2:
        return spec.title
    keys = " ".join(f'<span style="color:{colour}">━ {label}</span>'
                    for _, label, colour in spec.curves)
    return f"{spec.title} &nbsp; {keys}"


class _Axis(pg.AxisItem):
    """An axis that restores the painter after replaying its picture: the view is told not to
    save and restore the painter around every item (DontSavePainterState, a quarter of the
    paint time), and the axis picture is the one item that changes the painter's state.

    Its bounding rect is kept until its geometry or style changes: Qt asks for it three times
    per axis in every frame (to test it against the repainted region and for its pixmap
    cache), and pyqtgraph's computes it in Python each time."""

    _rect_geometry = None
    _rect = None

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802 (Qt name)
        geometry = self.geometry()
        if self._rect is None or geometry != self._rect_geometry:
            self._rect_geometry = geometry
            self._rect = super().boundingRect()
        return self._rect

    def setStyle(self, **kwargs) -> None:  # noqa: N802 (pyqtgraph name)
        self._rect = None  # tick length and label overhang are part of the rect
        super().setStyle(**kwargs)

    def setGrid(self, grid) -> None:  # noqa: N802 (pyqtgraph name)
        self._rect = None  # with a grid the rect covers the linked view
        super().setGrid(grid)

    def linkedViewChanged(self, view=None, newRange=None) -> None:  # noqa: N802
        if self.grid is not False:
            self._rect = None
        super().linkedViewChanged(view, newRange)

    def paint(self, p, *args) -> None:
        p.save()
        super().paint(p, *args)
        p.restore()


class _Ingest(threading.Thread):
    """Reads the source, decodes, fills the ring; optionally records."""

    def __init__(self, window: "LiveWindow"):
        super().__init__(name="rfv-live-reader", daemon=True)
        self.w = window
        self.stop = threading.Event()
        self.ended = False
        self.error: BaseException | None = None

    def run(self) -> None:
        w = self.w
        src, dec, rec = w.source, w.decoder, w.recorder
        rows_of = rec.telemetry_rows if rec is not None else TelemetryAccumulator().feed_rows
        plotted = COLUMNS[:-1]  # all but t_host come from the telemetry table
        take_sent = getattr(src, "take_sent", None)  # what the host wrote (rfv drive, replay)
        write_sent = getattr(rec, "write_sent", None)
        try:
            batch = BATCH_S if (rec is None and hasattr(src, "timeout")) else 0.0
            while not self.stop.is_set():
                t_read = time.monotonic()
                if take_sent is not None:
                    for t_sent, sent in take_sent():
                        if write_sent is not None:
                            write_sent(t_sent, sent)
                        w.reference.feed(t_sent, sent)
                data = src.read(65536)
                if not data:
                    if getattr(src, "at_end", False):
                        self.ended = True
                        return
                    if rec is not None:
                        rec.maybe_flush()
                    if not hasattr(src, "timeout"):
                        time.sleep(0.002)
                    continue
                t_ns = getattr(src, "receive_ns", 0) or time.time_ns()
                w.bytes_received += len(data)
                if rec is not None:
                    rec.write_raw(t_ns, data)
                if rec is not None:  # per frame: the recorder writes each frame's JSON sample
                    frames = dec.feed(data)
                    if not frames:
                        continue
                    table = rows_of(frames, t_ns * 1e-9)
                    rec.write_frames(t_ns, frames, table)
                    batches = [(f.batch.first_index, f.batch.count, f.batch.decimation)
                               for f in frames if f.batch is not None]
                else:  # the whole read as one block (rfv.protocol.block)
                    blk = dec.feed(data)
                    if not blk.telemetry_frames and not blk.frames:
                        continue
                    table = rows_of(blk.rows, t_ns * 1e-9)
                    frames, batches = blk.frames, blk.batches
                if len(table):
                    block = np.empty((len(table), len(COLUMNS)))
                    for k, name in enumerate(plotted):
                        block[:, k] = table[name]
                    block[:, -1] = t_ns * 1e-9
                    w.ring.extend(block)
                    w.last_flags = int(table["flags"][-1])
                for b in batches:
                    w.link.add(*b)
                for fr in frames:
                    if fr.name == "Status":
                        w.last_status = dict(fr.fields)
                    elif fr.name == "LinkStatus":
                        w.last_link_status = dict(fr.fields)
                # one consistent snapshot for the health line (the GUI thread reads it whole):
                # the link account and the decoder's RF counters after the same frames
                w.link_counts = (w.link.index_span, w.link.received, dec.rf_packets, dec.rf_bytes)
                if batch:  # let the port buffer collect a redraw's worth before the next read
                    self.stop.wait(max(0.0, batch - (time.monotonic() - t_read)))
        except BaseException as exc:  # reported on the GUI thread
            self.error = exc


class LiveWindow(QtWidgets.QMainWindow):
    """Live plots of one telemetry byte stream.

    source:     where the bytes come from: a pyserial object, rfv.transport.ReconnectingPort,
                a replay source, or any object with ``read(n) -> bytes`` (return b"" when
                nothing arrived; a source whose reads do not block should have no `timeout`
                attribute and is polled every 2 ms). Optional attributes used if present:
                ``receive_ns`` (host time of the last read, ns), ``events`` (list of
                rfv.transport.LinkEvent: "lost" ones count as link gaps), ``at_end`` (True
                once a finite source is exhausted), ``baud`` (for the wrong-baud hint).
    window_s:   visible time span in seconds (the rolling window; changeable in the toolbar).
    history_s:  seconds of samples kept in memory (ring capacity = history_s x rate_hz).
                ``take_sent()`` (list of (host time ns, bytes) the host wrote to the port
                since the last call: their Reference frames are drawn against the measured
                flat outputs, rfv.live.reference).
    recorder:   an rfv.capture.CaptureWriter: every byte and decoded frame is also recorded
                (and the sent bytes, if it has ``write_sent``).
    title:      window title (e.g. the port name).
    close_at_end: close the window when the source is exhausted (replay, tests).

    Pause (toolbar or Space) freezes the plots while the reader keeps ingesting; pyqtgraph's
    mouse zoom/pan works on every plot (x axes are linked; paused or not); moving the mouse
    over a plot shows a crosshair and the values of every curve at that time.
    `save_screenshot(path)` writes a PNG of the window.
    """

    def __init__(self, source, *, window_s: float = 10.0, history_s: float = 120.0,
                 rate_hz: float = 500.0, recorder=None, title: str = "rfv live",
                 close_at_end: bool = False, redraw_hz: float = 30.0, air_time=None, radio: str = ""):
        super().__init__()
        # batch link figures (rfv.capture.link): samples received / not sent / lost, and with
        # air_time (RF data bytes -> channel time of one packet on the radio profile `radio`)
        # the share of the channel the received packets use
        self.link = LinkAccount()
        self.last_link_status: dict | None = None
        self.air_time = air_time
        self.radio = radio
        self._link_hist: deque = deque(maxlen=64)
        self.link_period_s = 1.0 / rate_hz  # board time of one sample index
        self.air_share: float | None = None  # the last share shown (fraction of the channel)
        self.link_rate_hz: float | None = None  # the last samples/s shown
        self.link_counts: tuple | None = None  # (index span, received, RF packets, RF bytes), by _Ingest
        self.source = source
        self.recorder = recorder
        # without a recorder nothing needs one object per frame: reads are decoded as blocks
        self.decoder = StreamDecoder() if recorder is not None else BlockDecoder()
        self.ring = SampleRing(COLUMNS, int(history_s * rate_hz) + 1)
        self.reference = ReferenceTrack()
        self._ref_shown: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.window_s = float(window_s)
        self.history_s = float(history_s)
        self.close_at_end = close_at_end
        self.bytes_received = 0
        self.last_flags: int | None = None
        self.last_status: dict | None = None
        self.paused = False
        self.error: BaseException | None = None
        self._rate_hist: deque = deque(maxlen=64)
        self._cursor_x: float | None = None  # cursor, view x (t - t_latest)
        self._x_offset = 0.0  # t_board of the latest drawn sample
        self._ticks = 0
        self.setWindowTitle(title)
        self.resize(*DEFAULT_SIZE)
        self._build()
        self._ingest = _Ingest(self)
        self._ingest.start()
        self._timer = QtCore.QTimer(self)
        self._timer.timeout.connect(self._tick)
        self._timer.start(int(round(1000.0 / redraw_hz)))

    # -- layout --------------------------------------------------------------------------
    def _build(self) -> None:
        pg.setConfigOptions(antialias=False, foreground="#d0d0d0", background="#161a1f")
        self.setStyleSheet("QMainWindow, QToolBar { background: #0f1215; color: #d0d0d0; }"
                           " QToolBar QLabel { color: #d0d0d0; }"
                           " QToolButton { color: #d0d0d0; background: #1e2329;"
                           " border: 1px solid #3a414a; padding: 2px 10px; }"
                           " QToolButton:checked { background: #5a3030; }"
                           " QDoubleSpinBox { background: #1e2329; color: #d0d0d0; }")
        central = QtWidgets.QWidget()
        layout = QtWidgets.QVBoxLayout(central)
        layout.setContentsMargins(4, 4, 4, 4)
        self.health = QtWidgets.QLabel()
        self.health.setTextFormat(QtCore.Qt.RichText)
        self.health.setWordWrap(True)  # its width must not set the window's minimum width
        self.health.setMinimumWidth(200)
        self.health.setStyleSheet("QLabel { background: #0f1215; color: #d0d0d0; padding: 6px;"
                                  " font-family: monospace; font-size: 13px; }")
        layout.addWidget(self.health)
        self.graphics = pg.GraphicsLayoutWidget()
        view = QtWidgets.QGraphicsView.OptimizationFlag
        self.graphics.setOptimizationFlag(view.DontAdjustForAntialiasing, True)
        self.graphics.setOptimizationFlag(view.DontSavePainterState, True)
        # the background is one solid colour: filling it is cheaper than blitting the
        # cached background pixmap pyqtgraph asks for (0.9 ms of a 2.3 ms frame), and the
        # view paints every pixel it exposes, so Qt need not clear them first
        self.graphics.setCacheMode(QtWidgets.QGraphicsView.CacheModeFlag.CacheNone)
        self.graphics.viewport().setAttribute(QtCore.Qt.WidgetAttribute.WA_OpaquePaintEvent)
        layout.addWidget(self.graphics, 1)
        self.readout = QtWidgets.QLabel("move the mouse over a plot for values")
        self.readout.setWordWrap(True)
        self.readout.setMinimumWidth(200)
        self.readout.setStyleSheet("QLabel { color: #b0b0b0; font-family: monospace;"
                                   " padding: 2px 6px; }")
        layout.addWidget(self.readout)
        self.setCentralWidget(central)

        bar = self.addToolBar("controls")
        bar.setMovable(False)
        self.pause_action = QtGui.QAction("Pause", self)
        self.pause_action.setCheckable(True)
        self.pause_action.setShortcut(QtGui.QKeySequence(QtCore.Qt.Key_Space))
        self.pause_action.toggled.connect(self.set_paused)
        bar.addAction(self.pause_action)
        bar.addSeparator()
        bar.addWidget(QtWidgets.QLabel(" window "))
        self.window_spin = QtWidgets.QDoubleSpinBox()
        self.window_spin.setRange(0.1, self.history_s)
        self.window_spin.setDecimals(1)
        self.window_spin.setSuffix(" s")
        self.window_spin.setValue(self.window_s)
        self.window_spin.valueChanged.connect(self.set_window)
        bar.addWidget(self.window_spin)
        bar.addSeparator()
        shot = QtGui.QAction("Screenshot", self)
        shot.setShortcut(QtGui.QKeySequence.Save)
        shot.triggered.connect(self._screenshot_dialog)
        bar.addAction(shot)

        self.plots: list[pg.PlotItem] = []
        self._manual_y: set[int] = set()  # plots whose y range the user has set
        self.curves: dict[str, FastCurve] = {}
        self._decimator = PeakDecimator()  # the curves' points (rfv.live.decimate)
        self._shown_span: tuple[int, int] | None = None  # absolute sample indices drawn
        self._shown_copy: np.ndarray | None = None  # those samples, once asked for
        self._frozen: np.ndarray | None = None  # the samples shown while paused
        self._drawn_key = None  # what the last redraw drew (new samples redraw)
        self._labels: list[pg.TextItem] = []
        self._vlines: list[pg.InfiniteLine] = []
        self._layers: list[PlotLayer] = []
        for i, spec in enumerate(PLOTS):
            p = self.graphics.addPlot(row=i // 3, col=i % 3,
                                      axisItems={side: _Axis(side) for side in ("left", "bottom")})
            p.setTitle(_title_html(spec), size="10pt")
            p.setLabel("left", units=spec.unit or None)
            p.getAxis("left").setWidth(62)  # equal widths keep the crosshairs aligned
            for side in ("left", "bottom"):  # axes overlap the view box by their tick length:
                # painted from a pixmap when a frame repaints the view box (redrawn by Qt
                # only when the axis itself changes: new range, ticks or labels)
                p.getAxis(side).setCacheMode(QtWidgets.QGraphicsItem.CacheMode.DeviceCoordinateCache)
            for side in ("left", "bottom"):  # ticks and grid lines at major ticks only:
                p.getAxis(side).setStyle(maxTickLevel=0)  # a quarter of the paint time
            # no axis grid: the PlotLayer draws the grid lines with the curves, so the axes
            # (and their tick labels) are outside the region repainted every frame
            p.setXRange(-self.window_s, 0.0, padding=0)
            p.enableAutoRange(y=False)
            p.vb.sigRangeChangedManually.connect(lambda *_, k=i: self._manual_y.add(k))
            # the view box, the plot item and its title widget draw nothing themselves (the
            # title's text is a child item): Qt then neither paints them nor asks their Python
            # bounding rects in every frame
            for item in (p.vb, p, p.titleLabel):
                item.setFlag(item.GraphicsItemFlag.ItemHasNoContents, True)
            curves = []
            layer = PlotLayer(p, curves, grid_alpha=0.25)
            p.addItem(layer, ignoreBounds=True)  # below the crosshair and its label
            self._layers.append(layer)
            for column, label, colour in spec.curves:
                # width-1 (cosmetic) pens take the raster engine's fast line path
                curve = FastCurve(pg.mkPen(colour, width=1), name=label)
                p.addItem(curve)  # paints nothing: its data bounds serve the "A" button
                curves.append(curve)
                self.curves[column] = curve
            if i // 3 == 2:
                p.setLabel("bottom", "t − t_latest", units="s")
            else:
                p.getAxis("bottom").setStyle(showValues=False)  # x is shared: label the last row
            if self.plots:
                p.setXLink(self.plots[0])
            vline = pg.InfiniteLine(angle=90, movable=False,
                                    pen=pg.mkPen("#ffffff", width=1, style=QtCore.Qt.DashLine))
            vline.setVisible(False)
            p.addItem(vline, ignoreBounds=True)
            label = pg.TextItem(color="#ffffff", anchor=(0, 0), fill=pg.mkBrush(0, 0, 0, 160))
            label.setVisible(False)
            p.addItem(label, ignoreBounds=True)
            self._vlines.append(vline)
            self._labels.append(label)
            self.plots.append(p)
        self.plots[0].sigXRangeChanged.connect(self._zoomed_while_paused)
        # the measured curves with their row in what is drawn and their offset (the flags)
        self._measured = [(self.curves[c], _ROW[c], FLAG_OFFSET.get(c, 0.0)) for c in _ROW]
        # the plots whose y range follows the data (not the flags plot), and their curves'
        # rows, concatenated, for one reduceat over all plots
        fit = [(k, [_ROW[c] for c, _, _ in spec.curves]) for k, spec in enumerate(PLOTS) if spec.unit]
        self._fit_plots = [k for k, _ in fit]
        self._fit_items = [self.plots[k] for k, _ in fit]
        self._fit_order = np.array([r for _, rows in fit for r in rows])
        self._fit_starts = np.cumsum([0] + [len(rows) for _, rows in fit[:-1]])
        flags_plot = self.plots[-1]
        flags_plot.setYRange(-0.3, 3.3, padding=0)
        flags_plot.getAxis("left").setTicks([[(0, "stale"), (1, "fresh"), (2, "air"),
                                              (3, "contact")]])
        flags_plot.setMouseEnabled(y=False)
        self.graphics.scene().sigMouseMoved.connect(self._mouse_moved)
        # the grid of plots has a minimum size (axes, titles); a narrower view would cut off the
        # right-hand column, so the window cannot be made smaller than it
        frame = 2 * self.graphics.frameWidth()
        self.graphics.setMinimumSize(int(math.ceil(self.graphics.ci.minimumWidth())) + frame,
                                     int(math.ceil(self.graphics.ci.minimumHeight())) + frame)

    # -- controls ------------------------------------------------------------------------
    def set_paused(self, paused: bool) -> None:
        """Freeze (True) or resume (False) the plots; ingest continues either way."""
        if paused and not self.paused:
            self._frozen = self._shown  # what the curves show stays what curve_data gives
        self.paused = bool(paused)
        if not self.paused:
            self._drawn_key = None  # the next redraw replaces a zoomed view's points
        self.pause_action.setText("Resume" if paused else "Pause")
        if self.pause_action.isChecked() != self.paused:
            self.pause_action.setChecked(self.paused)
        self._update_health()

    def set_window(self, seconds: float) -> None:
        """Rolling window length in seconds."""
        self.window_s = max(0.1, min(float(seconds), self.history_s))
        if abs(self.window_spin.value() - self.window_s) > 1e-9:
            self.window_spin.setValue(self.window_s)
        self.plots[0].setXRange(-self.window_s, 0.0, padding=0)
        self._redraw()

    def _screenshot_dialog(self) -> None:
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save screenshot",
                                                        "rfv-live.png", "PNG (*.png)")
        if path:
            self.save_screenshot(path)

    def save_screenshot(self, path: str) -> str:
        """Redraw now and write the window as a PNG to `path`; returns the path."""
        self._redraw()
        QtWidgets.QApplication.processEvents()
        if not self.grab().save(str(path), "PNG"):
            raise RfvError(f"cannot write screenshot {path}")
        return str(path)

    # -- data access ---------------------------------------------------------------------
    def curve_data(self, column: str) -> tuple[np.ndarray, np.ndarray]:
        """(t_board [s], values [SI]) of every sample the curve of `column` currently shows
        (before the per-pixel peak reduction that only affects drawing)."""
        if column in self._ref_shown:
            return self._ref_shown[column]
        if self._shown is None or column not in self.ring.index:
            return np.zeros(0), np.zeros(0)
        return self._shown[0], self._shown[self.ring.index[column]]

    @property
    def ended(self) -> bool:
        """True once a finite source (replay) is exhausted and everything is drawn."""
        return self._ingest.ended

    # -- drawing -------------------------------------------------------------------------
    @property
    def _shown(self) -> np.ndarray | None:
        """The samples the curves show (columns x samples, a copy): frozen while paused,
        otherwise read from the ring buffer (the span of the last redraw)."""
        if self._frozen is not None:
            return self._frozen
        if self._shown_span is None:
            return None
        if self._shown_copy is None:  # copied once per redraw, when asked (cursor, tests)
            first, end = self._shown_span
            with self.ring.lock:
                view = self.ring.latest()
                base = self.ring.count - view.shape[1]  # absolute index of view[:, 0]
                self._shown_copy = view[:, max(first - base, 0):max(end - base, 0)].copy()
        return self._shown_copy

    def _redraw(self) -> None:
        """Roll mode: the curves hold board time t_board and are shifted by -t_latest, so
        the x axes stay at [-window, 0] and never need new ticks; y ranges only change when
        the data leaves them or fills less than a third of them. Static axes are what keep
        a 30 Hz redraw of nine plots cheap. A redraw with no new sample, the same window and
        the same plot width changes nothing and repaints nothing."""
        if self.paused:
            return
        self._frozen = None
        ring = self.ring
        nbins = max(int(self.plots[0].vb.width()) // 2, 25)  # a min and a max per 2 pixels
        n_ref = len(self.reference)
        x_lo, x_hi = self.plots[0].vb.viewRange()[0]
        # zoomed in while running (mouse wheel, or a zoom kept after resuming): the span in view
        # is reduced on its own, at the resolution of the plot's width
        zoom = (x_lo, x_hi) if x_hi - x_lo < 0.98 * self.window_s else None
        key = (ring.count, self.window_s, nbins, n_ref, zoom)
        if key == self._drawn_key:
            return
        with ring.lock:  # the decimation reads the ring in place (and copies what it keeps)
            view = ring.latest()
            m = view.shape[1]
            if m == 0:
                return
            t = view[0]
            start = int(np.searchsorted(t, t[-1] - self.window_s, side="left"))
            end = m
            if zoom is not None:
                start = max(int(np.searchsorted(t, t[-1] + x_lo, side="left")) - 1, start)
                end = max(min(int(np.searchsorted(t, t[-1] + x_hi, side="right")) + 1, m), start)
            first = ring.count - m + start  # absolute index of the first visible sample
            if zoom is None:
                x, y = self._decimator.update(t[start:], view[1:_T_HOST, start:], first, nbins)
            else:
                x, y = decimate(t[start:end], view[1:_T_HOST, start:end], first, bin_size(end - start, nbins))
            if np.may_share_memory(x, view):  # few samples, drawn as they are: not views
                x, y = x.copy(), y.copy()
            self._shown_span = (first, ring.count - m + end)
            self._shown_copy = None
            self._x_offset = float(t[-1])
        self._drawn_key = key
        lo, hi = self._show(x, y)
        ref = self._draw_reference(self._shown) if n_ref else {}
        # each plot's minimum and maximum over its curves, all plots in one numpy call each
        plot_lo = np.minimum.reduceat(lo[self._fit_order], self._fit_starts).tolist()
        plot_hi = np.maximum.reduceat(hi[self._fit_order], self._fit_starts).tolist()
        for k, p, y0, y1 in zip(self._fit_plots, self._fit_items, plot_lo, plot_hi):
            if k not in self._manual_y and not p.vb.state["autoRange"][1]:
                if k in ref:
                    y0, y1 = min(y0, ref[k][0]), max(y1, ref[k][1])
                self._fit_y(p, y0, y1)
        if self._cursor_x is not None:
            self._update_readout(self._cursor_x)

    def _show(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Give the curves the drawn points x (t_board [s]) and y (the plotted columns,
        COLUMNS[1:-1], x points), x shifted by -t_latest; returns each row's min and max."""
        x = x - self._x_offset
        if x.size:
            lo, hi = y.min(axis=1), y.max(axis=1)
        else:
            lo, hi = np.full(y.shape[0], np.inf), np.full(y.shape[0], -np.inf)
        for curve, k, off in self._measured:
            curve.setData(x, y[k] + off if off else y[k])
        for layer in self._layers:
            layer.refresh()
        return lo, hi

    def _draw_zoomed(self, block: np.ndarray, x_range: tuple[float, float]) -> None:
        """Paused and zoomed: the samples of `block` in view, at full resolution (peak
        decimation for this span alone)."""
        x = block[0] - self._x_offset
        i0 = max(int(np.searchsorted(x, x_range[0])) - 1, 0)
        i1 = int(np.searchsorted(x, x_range[1])) + 1
        t, y = block[0, i0:i1], block[1:_T_HOST, i0:i1]
        nbins = max(int(self.plots[0].vb.width()) // 2, 25)
        self._show(*decimate(t, y, i0, bin_size(t.size, nbins)))

    def _plot_of(self, column: str) -> int:
        return next(k for k, spec in enumerate(PLOTS) if any(c == column for c, _, _ in spec.curves))

    def _add_reference_curves(self) -> None:
        """The reference curves, added to their plots when the first Reference is seen."""
        for ref_col, measured, label in REFERENCE_CURVES:
            k = self._plot_of(measured)
            curve = FastCurve(pg.mkPen(REFERENCE_COLOUR, width=1), name=label)
            self.plots[k].addItem(curve)
            self._layers[k].curves.append(curve)
            self.curves[ref_col] = curve
            spec = PLOTS[k]
            self.plots[k].setTitle(f'{_title_html(spec)} &nbsp; <span style="color:{REFERENCE_COLOUR}">'
                                   f'━ reference</span>', size="10pt")

    def _draw_reference(self, block: np.ndarray) -> dict[int, tuple[float, float]]:
        """Give the reference curves the Reference samples inside the shown board-time span
        (rfv.live.reference); returns {plot index: (min, max)} of what they show."""
        rows = self.reference.rows()
        if len(rows) == 0:
            return {}
        if "ref_yF_dot" not in self.curves:
            self._add_reference_curves()
        idx = self.ring.index
        shown = on_board_clock(rows, block[0], block[idx["t_host"]], block[idx["sigma"]])
        self._ref_shown = shown
        out: dict[int, tuple[float, float]] = {}
        for ref_col, measured, _ in REFERENCE_CURVES:
            t, v = shown.get(ref_col, (np.zeros(0), np.zeros(0)))
            self.curves[ref_col].setData(t - self._x_offset, v)
            if len(v):
                k = self._plot_of(measured)
                out[k] = (float(v.min()), float(v.max()))
        return out

    def _zoomed_while_paused(self, *_):
        if self.paused and self._frozen is not None and self._frozen.shape[1]:
            x0, x1 = self.plots[0].vb.viewRange()[0]
            self._draw_zoomed(self._frozen, (x0, x1))

    @staticmethod
    def _fit_y(p: pg.PlotItem, lo: float, hi: float) -> None:
        (y0, y1) = p.vb.state["viewRange"][1]  # what viewRange() copies
        span = max(hi - lo, 1e-3, 1e-3 * max(abs(lo), abs(hi)))
        if lo < y0 or hi > y1 or (y1 - y0) > 3.0 * span:
            p.setYRange(lo - 0.15 * span, hi + 0.15 * span, padding=0)

    def _tick(self) -> None:
        ing = self._ingest
        if ing.error is not None and self.error is None:
            self.error = ing.error
            self.close()
            return
        self._redraw()
        self._ticks += 1
        if self._ticks % 10 == 0 or ing.ended:  # the health line at 3 Hz is plenty
            self._update_health()
        if ing.ended and self.close_at_end:
            self.close()

    def _update_health(self) -> None:
        d = self.decoder
        now = time.monotonic()
        self._rate_hist.append((now, d.frames))
        while len(self._rate_hist) > 2 and now - self._rate_hist[0][0] > 1.0:
            self._rate_hist.popleft()
        t0, n0 = self._rate_hist[0]
        rate = (d.frames - n0) / (now - t0) if now > t0 else 0.0
        events = getattr(self.source, "events", [])
        gaps = sum(1 for e in events if e.kind == "lost")
        connected = getattr(self.source, "connected", True)

        def tag(text, ok):
            colour = "#7bd88f" if ok else "#ff6b6b"
            return f'<span style="color:{colour}">{text}</span>'

        parts = [tag("LINK UP" if connected else "LINK LOST", connected),
                 f"t_board {self._x_offset:9.3f} s", f"{rate:6.1f} frames/s",
                 f"frames {d.frames}",
                 tag(f"CRC failures {d.crc_failures}", d.crc_failures == 0),
                 tag(f"frames lost {d.seq_gaps}", d.seq_gaps == 0),
                 tag(f"link gaps {gaps}", gaps == 0)]
        if self.last_flags is not None:
            fresh = bool(self.last_flags >> _FLAG_BITS["ins_fresh"] & 1)
            fault = bool(self.last_flags >> _FLAG_BITS["ins_fault"] & 1)
            contact = bool(self.last_flags >> _FLAG_BITS["wheel_contact"] & 1)
            parts.append(tag("INS FAULT" if fault else ("INS fresh" if fresh else "INS STALE"),
                             fresh and not fault))
            parts.append(tag("wheels: contact" if contact else "wheels: airborne", True))
        parts += self._link_parts(now, tag)
        if self.last_status is not None:
            s = self.last_status
            parts.append(f"fw {s.get('fw_major', 0)}.{s.get('fw_minor', 0)}."
                         f"{s.get('fw_patch', 0)} cpu {100 * s.get('cpu_load', 0.0):.0f}%")
        if d.frames == 0 and self.bytes_received >= WRONG_BAUD_BYTES:
            parts.append(tag(wrong_baud_message(self.bytes_received,
                                                getattr(self.source, "baud", None)), False))
        if self._ingest.ended:
            parts.append("end of stream")
        if self.paused:
            parts.append(tag("PAUSED", False))
        self.health.setText("&nbsp;│&nbsp;".join(parts))

    def _link_parts(self, now: float, tag) -> list[str]:
        """Batch link: samples received per second of board time over the last second of it
        (the span of the sample indices received), decimation k, not sent vs lost, dropped at
        the board (LinkStatus) and the share of the profile's channel the RF packets received
        in that second take (rfv.capture.link.air_share: the decoder's RF packets and bytes).
        Board time, not wall time: the figures are the stream's, however it is read."""
        a = self.link
        counts = self.link_counts
        if a.received == 0 or counts is None:
            return []
        span, received, packets, rf_bytes = counts
        if not self._link_hist or self._link_hist[-1][0] != span:  # a redraw without new samples adds nothing
            self._link_hist.append(counts)
        period = self.link_period_s
        while len(self._link_hist) > 2 and (span - self._link_hist[1][0]) * period >= 1.0:
            self._link_hist.popleft()
        s0, r0, p0, b0 = self._link_hist[0]
        dt = (span - s0) * period
        self.link_rate_hz = (received - r0) / dt if dt > 0 else None
        out = [f"{self.link_rate_hz:6.1f} samples/s k={a.k}" if dt > 0 else f"k={a.k}",
               f"not sent {a.not_sent}", tag(f"lost {a.lost}", a.lost == 0)]
        ls = self.last_link_status
        if ls is not None:
            out.append(tag(f"board dropped {ls['samples_dropped']}", ls["samples_dropped"] == 0))
        if self.air_time is not None and dt > 0 and packets > p0:
            self.air_share = air_share(packets - p0, rf_bytes - b0, dt, self.air_time)
            out.append(tag(f"air {100 * self.air_share:.0f}% {self.radio}", self.air_share <= 0.9))
        return out

    # -- cursor readout ------------------------------------------------------------------
    def _mouse_moved(self, pos) -> None:
        for p in self.plots:
            if p.sceneBoundingRect().contains(pos):
                self._cursor_x = float(p.vb.mapSceneToView(pos).x())
                self._update_readout(self._cursor_x)
                return

    def _update_readout(self, x_cursor: float) -> None:
        t_cursor = x_cursor + self._x_offset
        values = []
        for p, spec, vline, label in zip(self.plots, PLOTS, self._vlines, self._labels):
            vline.setPos(x_cursor)
            vline.setVisible(True)
            lines = []
            curves = [(c, n) for c, n, _ in spec.curves]
            curves += [(r, n) for r, m, n in REFERENCE_CURVES if r in self._ref_shown and any(
                m == c for c, _, _ in spec.curves)]
            for column, name in curves:
                x, y = self.curve_data(column)
                if len(x) == 0:
                    continue
                i = int(np.clip(np.searchsorted(x, t_cursor), 0, len(x) - 1))
                if i > 0 and abs(x[i - 1] - t_cursor) < abs(x[i] - t_cursor):
                    i -= 1
                if spec.unit:
                    lines.append(f"{name} = {y[i]:+.4f} {spec.unit}")
                else:
                    lines.append(f"{name} = {'yes' if y[i] > 0.5 else 'no'}")
                values.append(f"{name}={y[i]:+.4f}")
            (x0, x1), (y0, y1) = p.vb.viewRange()
            label.setText("\n".join(lines))
            label.setPos(x0, y1)
            label.setVisible(bool(lines))
        self.readout.setText(f"t_board = {t_cursor:.4f} s   " + "  ".join(values))

    # -- lifetime ------------------------------------------------------------------------
    def stop(self) -> None:
        """Stop the reader thread (idempotent)."""
        self._timer.stop()
        self._ingest.stop.set()
        self._ingest.join(timeout=2.0)

    def closeEvent(self, event) -> None:  # noqa: N802 (Qt name)
        self.stop()
        super().closeEvent(event)


# Qt's offscreen platform plugin warns on every window resize that it "does not support
# propagateSizeHints()": true, harmless, and noise in `rfv demo` without a display.
_QUIET = ("does not support propagateSizeHints",)


def _qt_messages(mode, context, message) -> None:
    if not any(q in message for q in _QUIET):
        print(message, file=sys.stderr)


def _app() -> QtWidgets.QApplication:
    app = QtWidgets.QApplication.instance()
    if app is None:
        QtCore.qInstallMessageHandler(_qt_messages)
        app = QtWidgets.QApplication([])
    return app


def open_live_window(source, **kwargs) -> LiveWindow:
    """Create (and show) a LiveWindow on `source`; see LiveWindow for the arguments.
    Creates the QApplication if there is none. The caller runs the Qt event loop."""
    _app()
    window = LiveWindow(source, **kwargs)
    window.show()
    return window


def freeze_startup_heap() -> None:
    """Collect once, then exempt every object alive now (the imported modules, Qt's
    wrappers, the window) from the cyclic garbage collector: each redraw allocates short-lived
    objects, and the collections they trigger would otherwise traverse that whole heap again
    and again (a few per cent of a core at 30 Hz). For a process that runs one window (the
    commands); objects made later are collected as usual. Only the first call freezes."""
    global _heap_frozen
    if not _heap_frozen:
        _heap_frozen = True
        gc.collect()
        gc.freeze()


_heap_frozen = False


@contextlib.contextmanager
def _close_on_signals(window: LiveWindow):
    """Ctrl-C (SIGINT) closes the window like its close button (the capture is finished, the
    screenshot written, the command's summary printed; a KeyboardInterrupt raised inside a Qt
    slot would only be printed). Python runs the handler at the next redraw timer, so it
    takes effect within one redraw. SIGTERM is the command's (rfv.cli: close, then exit 143)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, lambda *_: window.close())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def run_live(source, *, duration: float | None = None, screenshot: str | None = None,
             **kwargs) -> LiveWindow:
    """Open a LiveWindow on `source` and run the Qt event loop until the window is closed,
    `duration` s have passed, or (with close_at_end=True) the source is exhausted. Saves a
    screenshot first if `screenshot` is a path. Re-raises an error of the reader thread
    (RfvError: e.g. the recording disk is full)."""
    app = _app()
    window = open_live_window(source, **kwargs)
    freeze_startup_heap()
    if duration is not None:
        QtCore.QTimer.singleShot(int(duration * 1000), window.close)
    if screenshot:
        window.destroyed.connect(lambda *_: None)
        _orig_close = window.closeEvent

        def close_with_shot(event, _orig=_orig_close):
            window._ingest.stop.set()
            window._ingest.join(timeout=2.0)
            window.paused = False
            window.save_screenshot(screenshot)
            _orig(event)
        window.closeEvent = close_with_shot
    with _close_on_signals(window):
        app.exec()
    window.stop()
    if window.error is not None:
        if isinstance(window.error, RfvError):
            raise window.error
        raise RfvError(f"reading the link failed: {window.error}")
    return window
