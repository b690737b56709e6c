"""What the live window draws inside each plot: polylines filled straight from numpy arrays,
and one item per plot that paints its grid and all its curves in a single paint() call.

pyqtgraph's PlotCurveItem recomputes data bounds, pixel padding and a QPainterPath in Python
every time Qt asks for its bounding rect or paints it, and the axes' grid lines make every
axis picture (tick labels included) replay under every frame. Here:

- `FastCurve` holds one curve: `setData` fills a QPolygonF in place from the numpy arrays
  (`xData`/`yData` kept like PlotCurveItem, `dataBounds` for the ViewBox's "A" auto-range
  button, the legend reads its pen and visibility). It paints nothing itself.
- `PlotLayer` (one per plot, bounding rect = the view rect, so it changes only on zoom/pan,
  not every frame) paints the plot's major grid lines (at the axes' major tick values, cached
  per view range) and then the polylines of its visible curves (width-1 cosmetic pens: the
  raster engine's fast line path). The axes draw no grid, so the repainted region of a
  frame (the view boxes) does not touch the axes or titles and their pictures stay put.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
import pyqtgraph.functions as fn
from pyqtgraph.Qt import QtCore, QtGui

_EMPTY = QtCore.QRectF()
_ANTIALIASING = QtGui.QPainter.RenderHint.Antialiasing


class FastCurve(pg.GraphicsObject):
    """One curve's data (x [s], y [SI]) as a QPolygonF; drawn by its plot's PlotLayer."""

    def __init__(self, pen, name: str = ""):
        super().__init__()
        self.setFlag(self.GraphicsItemFlag.ItemHasNoContents, True)
        self._pen = fn.mkPen(pen)
        self._pen.setCosmetic(True)
        self._name = name
        self.opts = {"pen": self._pen, "name": name, "antialias": False, "symbol": None}
        self.xData = np.zeros(0)
        self.yData = np.zeros(0)
        self.poly = fn.create_qpolygonf(0)
        self.points = 0  # len(poly)
        self._xy = np.zeros((0, 2))  # the polygon's memory as a numpy (points, 2) array

    @property
    def pen(self) -> QtGui.QPen:
        return self._pen

    def name(self) -> str:
        return self._name

    def setData(self, x: np.ndarray, y: np.ndarray) -> None:  # noqa: N802
        """Show the points (x[i], y[i]) (float arrays of equal length, finite)."""
        self.xData, self.yData = x, y
        n = len(x)
        if n != self.points:  # a new polygon (and view of its memory) only when n changes
            self.poly = fn.create_qpolygonf(n)
            self._xy = fn.ndarray_from_qpolygonf(self.poly) if n else np.zeros((0, 2))
            self.points = n
        self._xy[:, 0] = x
        self._xy[:, 1] = y

    def dataBounds(self, ax: int, frac: float = 1.0, orthoRange=None):  # noqa: N802
        d = self.xData if ax == 0 else self.yData
        if len(d) == 0:
            return None, None
        return float(np.min(d)), float(np.max(d))

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return _EMPTY

    def paint(self, p, *args) -> None:
        pass


class PlotLayer(pg.GraphicsObject):
    """Grid and curves of one plot, painted together (add it to the plot before the curves'
    overlays, e.g. the crosshair, so those stay on top)."""

    def __init__(self, plot: pg.PlotItem, curves: list[FastCurve], grid_alpha: float = 0.25):
        super().__init__()
        self.plot = plot
        self.curves = curves
        # the grid colour blended over the background once, here: opaque lines take the
        # raster engine's solid fill path (alpha-blended lines cost several times more)
        fg = fn.mkColor(pg.getConfigOption("foreground"))
        bg = fn.mkColor(pg.getConfigOption("background"))
        colour = QtGui.QColor(*(round(grid_alpha * f + (1.0 - grid_alpha) * b)
                                for f, b in zip(fg.getRgb()[:3], bg.getRgb()[:3])))
        self._grid_pen = QtGui.QPen(colour)
        self._grid_pen.setCosmetic(True)
        self._grid_pen.setWidth(1)
        self._grid: list[QtCore.QLineF] | None = None
        self._rect = QtCore.QRectF()

    def refresh(self) -> None:
        """The curves have new data: repaint (the bounding rect stays the view rect)."""
        self.update()

    def viewRangeChanged(self) -> None:  # noqa: N802 (pyqtgraph hook: zoom, pan, resize)
        self.prepareGeometryChange()
        self._rect = QtCore.QRectF()
        self._grid = None

    def viewTransformChanged(self) -> None:  # noqa: N802 (pyqtgraph hook: the view resized)
        self._grid = None  # the tick spacing depends on the plot's size in pixels

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        if self._rect.isNull():
            self._rect = QtCore.QRectF(self.plot.vb.viewRect())
        return self._rect

    def _axis_values(self, side: str, lo: float, hi: float, length_px: float) -> list[float]:
        """Major tick values of an axis over [lo, hi] (what its grid lines mark)."""
        axis = self.plot.getAxis(side)
        if axis._tickLevels is not None:  # explicit ticks (setTicks)
            return [v for v, _ in axis._tickLevels[0]]
        if length_px <= 0 or hi <= lo:
            return []
        return list(axis.tickValues(lo, hi, length_px)[0][1])

    def _grid_lines(self) -> list[QtCore.QLineF]:
        """The grid lines (view coordinates), computed again only after the view's range or
        size changed (viewRangeChanged, viewTransformChanged)."""
        if self._grid is None:
            vb = self.plot.vb
            (x0, x1), (y0, y1) = vb.viewRange()
            lines = [QtCore.QLineF(x, y0, x, y1)
                     for x in self._axis_values("bottom", x0, x1, vb.width()) if x0 <= x <= x1]
            lines += [QtCore.QLineF(x0, y, x1, y)
                      for y in self._axis_values("left", y0, y1, vb.height()) if y0 <= y <= y1]
            self._grid = lines
        return self._grid

    def paint(self, p, *args) -> None:
        # the view does not restore the painter between items (DontSavePainterState): set
        # everything this paint depends on
        p.setRenderHint(_ANTIALIASING, False)
        grid = self._grid if self._grid is not None else self._grid_lines()
        if grid:
            p.setPen(self._grid_pen)
            p.drawLines(grid)
        for c in self.curves:
            if c.points >= 2 and c.isVisible():
                p.setPen(c._pen)
                p.drawPolyline(c.poly)
