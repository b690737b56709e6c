"""What a MATLAB or pandas user gets from `rfv export`: a .mat with the units and descriptions
as structs MATLAB shows, and the docs/host.md pandas snippet that plots Fig. 4 runs."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest

from hostframes import stream_bytes
from hostsupport import REPO, rfv
from rfv.capture import CaptureWriter


@pytest.fixture(scope="module")
def capture(tmp_path_factory):
    path = tmp_path_factory.mktemp("exp") / "run.mcap"
    with CaptureWriter(str(path)) as w:
        data = stream_bytes(1000, status_every=250)
        for k in range(0, len(data), 320):
            w.write_raw(time.time_ns(), data[k:k + 320])
    return path


def test_mat_has_units_and_descriptions(capture, tmp_path):
    import scipy.io

    from rfv.protocol.table import TELEMETRY_COLUMNS
    out = tmp_path / "run.mat"
    r = rfv("export", str(capture), "-o", str(out))
    assert r.returncode == 0, r.stderr
    m = scipy.io.loadmat(out, squeeze_me=True, struct_as_record=False)
    columns = TELEMETRY_COLUMNS + ["t_host"]
    assert m["alpha"].shape == (1000,)
    units, desc = m["units"], m["description"]
    assert sorted(units._fieldnames) == sorted(columns) == sorted(desc._fieldnames)
    assert units.alpha == "rad" and units.t_board == "s" and units.yF_dot == "m/s"
    assert units.wx == "rad/s" and units.t_host == "s" and units.seq == "-" and units.ins_fresh == "-"
    assert desc.alpha.startswith("pitch alpha") and "Eq. 61" in desc.yF_dot
    assert desc.ins_fresh == "flag bit ins_fresh of flags (0/1)"
    assert all(getattr(desc, c) for c in columns)
    # read back by rfv itself: the structs are not taken for columns
    from rfv.protocol.table import read_table
    assert len(read_table(out)) == 1000


def test_the_pandas_snippet_of_the_docs_plots_fig4(capture, tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    import matplotlib
    matplotlib.use("Agg")
    doc = (REPO / "docs" / "host.md").read_text()
    snippet = re.search(r"```python\n(import pandas.*?)```", doc, flags=re.S).group(1)
    assert len(snippet.strip().splitlines()) == 5
    r = rfv("export", str(capture), "-o", str(tmp_path / "run.csv"))
    assert r.returncode == 0, r.stderr
    monkeypatch.chdir(tmp_path)
    exec(compile(snippet, "docs/host.md", "exec"), {})
    png = tmp_path / "fig4.png"
    assert png.stat().st_size > 10000
    img = matplotlib.image.imread(png)
    assert img.shape[0] > 300 and float(np.std(img)) > 0.05  # a drawn figure, not blank


def test_the_matlab_snippet_names_what_the_export_holds():
    doc = (REPO / "docs" / "host.md").read_text()
    snippet = re.search(r"```matlab\n(.*?)```", doc, flags=re.S).group(1)
    assert len(snippet.strip().splitlines()) == 5
    for name in re.findall(r"S\.(\w+)", snippet):
        assert name in ("units", "description", "t_board", "alpha", "alpha_dot"), name
