"""Foxglove bridge soak: 60 s of 500 frames/s through `rfv bridge` to a WebSocket client;
prints the delivery rate, lost samples and the bridge's memory over time (no growth wanted)."""

from __future__ import annotations

import os

import numpy as np
import pytest

pytest.importorskip("foxglove")
pytest.importorskip("websockets")

from foxglove_client import serve_pty  # noqa: E402


@pytest.mark.slow
def test_bench_foxglove_soak_60s():
    client, n, err, rss = serve_pty(60.0, rss_every_s=5.0)
    tel = client.messages["/rfv/telemetry"]
    recv = np.array([r for _, _, r in tel])
    rate = (len(tel) - 1) / (recv[-1] - recv[0])
    print(f"\nload average {os.getloadavg()}")
    print(f"foxglove soak: {len(tel)} of {n} samples delivered ({n - len(tel)} lost), "
          f"{rate:.1f} samples/s at the client")
    print("bridge RSS [MiB] every 5 s: " + " ".join(f"{v / 1024:.1f}" for v in rss))
    print(f"growth from 1 s to the end: {(rss[-1] - rss[0]) / 1024:+.2f} MiB")
    assert len(tel) == n
