"""The simulated truth streamed instead of kept: the same rows, nothing held in memory, and the
same port bytes (a board reset reads the last tick's truth, which the board keeps either way)."""

import numpy as np

from rfv.sil import runner, scenarios
from rfv.sil.board import SimBoard
from rfv.sil.plant import TRUTH_COLUMNS


def _board(**kw):
    return SimBoard(scenarios.get("yaw-kick").board_config(seed=4, **kw))


def test_streamed_truth_equals_the_kept_truth_and_keeps_nothing(tmp_path):
    kept = _board(resets=[0.4])
    data_kept = kept.run(1.0)
    truth = kept.truth()
    kept.close()
    streamed = _board(resets=[0.4])
    sink = runner.TruthCsv(tmp_path / "truth.csv", TRUTH_COLUMNS, block=64)
    streamed.stream_truth(sink)
    data_streamed = streamed.run(1.0)
    assert streamed.truth_rows == [] and sink.rows == 448  # written in blocks of 64 so far
    sink.close()
    streamed.close()
    assert data_streamed == data_kept  # the reset at 0.4 s behaves the same
    assert truth.shape == (501, len(TRUTH_COLUMNS))
    got = np.loadtxt(tmp_path / "truth.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(got, truth, rtol=1e-9, atol=1e-12)  # %.10g
    assert (tmp_path / "truth.csv").read_text().splitlines()[0] == ",".join(TRUTH_COLUMNS)
