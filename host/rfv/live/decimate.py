"""Peak (min/max) decimation of the live window's curves, kept up to date incrementally.

A curve of n samples drawn into a plot of w pixels needs no more than about one point per
pixel. The samples are grouped in bins of `ds` consecutive samples; each bin is drawn as two
points: its minimum and its maximum (the one nearer the bin's first sample first, so a
rising bin draws min then max), at the times of the bin's first and last sample. Spikes stay
visible and slopes stay slopes.

The bins are aligned to the samples' absolute index (the ring buffer's running count), not
to the newest sample: a bin, once complete, never changes, so `PeakDecimator` computes each
bin once and only the samples that arrived since the last redraw are reduced. The visible
samples before the first complete bin and after the last one are drawn as they are.
`decimate` computes the same result from scratch (the reference the tests compare with, and
the paused-and-zoomed view, which draws only the samples in view).
"""

from __future__ import annotations

import numpy as np


def bin_size(n: int, nbins: int, current: int | None = None) -> int:
    """Samples per bin for n visible samples and at most about `nbins` bins. `current` is
    kept while it stays within 0.8 to 1.25 times the exact figure (n changes by a sample or
    two from one redraw to the next; a new bin size recomputes every bin)."""
    want = max(-(-n // max(nbins, 1)), 1)
    if current is not None and 0.8 * want <= current <= 1.25 * want:
        return current
    return want


def _reduce(t: np.ndarray, y: np.ndarray, ds: int) -> tuple[np.ndarray, np.ndarray]:
    """Bins of exactly `ds` samples: t (k*ds,) and y (rows, k*ds) -> the bins' two points,
    x (2k,) and y (rows, 2k)."""
    rows = y.shape[0]
    k = t.size // ds
    # the bins' samples as the outer axis: numpy's min/max over an outer axis run as whole
    # rows (several times faster than over a short inner axis, even with this copy)
    by_sample = np.ascontiguousarray(y.reshape(rows, k, ds).transpose(2, 0, 1))
    lo, hi = by_sample.min(axis=0), by_sample.max(axis=0)
    first = by_sample[0]
    lo_first = np.abs(first - lo) <= np.abs(first - hi)
    out = np.empty((rows, 2 * k))
    out[:, 0::2] = np.where(lo_first, lo, hi)
    out[:, 1::2] = np.where(lo_first, hi, lo)
    x = np.empty(2 * k)
    x[0::2] = t[0::ds]
    x[1::2] = t[ds - 1::ds]
    return x, out


def decimate(t: np.ndarray, y: np.ndarray, first: int, ds: int) -> tuple[np.ndarray, np.ndarray]:
    """Samples t (n,) [s], y (rows, n), the first of absolute index `first`, in bins of `ds`
    samples aligned to multiples of ds: -> (x (m,) [s], y (rows, m)) as drawn."""
    n = t.size
    if ds < 2 or n == 0:
        return t, y
    a = -(-first // ds) * ds - first  # offset of the first complete bin
    e = (first + n) // ds * ds - first  # end of the last complete bin
    if e <= a:
        return t, y
    xb, yb = _reduce(t[a:e], y[:, a:e], ds)
    return (np.concatenate((t[:a], xb, t[e:])),
            np.concatenate((y[:, :a], yb, y[:, e:]), axis=1))


class PeakDecimator:
    """`decimate` of a growing stream of samples, each complete bin computed once.

    update(t, y, first, nbins): t (n,) and y (rows, n) are the visible samples (the first of
    absolute index `first`; indices only grow, and a sample's values never change); returns
    what `decimate(t, y, first, ds)` returns, with ds = `bin_size(n, nbins, ds)`.
    """

    def __init__(self):
        self.ds: int | None = None
        self._j0 = 0  # absolute bin index of the first cached bin
        self._x = np.zeros(0)  # cached bins' points (2 per bin)
        self._y: np.ndarray | None = None
        self.bins_computed = 0  # bins reduced in total (what the cache saves shows here)

    def reset(self) -> None:
        self.ds = None
        self._x = np.zeros(0)
        self._y = None

    def update(self, t: np.ndarray, y: np.ndarray, first: int, nbins: int
               ) -> tuple[np.ndarray, np.ndarray]:
        n = t.size
        ds = bin_size(n, nbins, self.ds)
        if ds < 2 or n == 0:
            self.reset()
            return t, y
        if ds != self.ds or self._y is None or self._y.shape[0] != y.shape[0]:
            self.ds, self._j0 = ds, -(-first // ds)
            self._x, self._y = np.zeros(0), np.zeros((y.shape[0], 0))
        end = first + n
        j_first, j_end = -(-first // ds), end // ds  # complete bins in view: [j_first, j_end)
        if j_end <= j_first:
            return t, y
        cached_end = self._j0 + self._x.size // 2
        if cached_end < j_first or self._j0 > j_first:  # the cache does not join the view
            self._j0, cached_end = j_first, j_first
            self._x, self._y = np.zeros(0), np.zeros((y.shape[0], 0))
        if j_end > cached_end:  # reduce the bins completed since the last update
            lo = cached_end * ds - first
            hi = j_end * ds - first
            xb, yb = _reduce(t[lo:hi], y[:, lo:hi], ds)
            self.bins_computed += j_end - cached_end
            self._x = np.concatenate((self._x, xb))
            self._y = np.concatenate((self._y, yb), axis=1)
        drop = 2 * (j_first - self._j0)  # bins that left the view
        keep = 2 * (j_end - j_first)
        self._x, self._y = self._x[drop:], self._y[:, drop:]
        self._j0 = j_first
        a = j_first * ds - first
        e = j_end * ds - first
        return (np.concatenate((t[:a], self._x[:keep], t[e:])),
                np.concatenate((y[:, :a], self._y[:, :keep], y[:, e:]), axis=1))
