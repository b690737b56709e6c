"""`rfv bridge` (and `rfv live --foxglove`) serve the decoded link over the Foxglove WebSocket
protocol: schemas advertised as in a capture, every sample delivered at 500 Hz, no memory growth."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from foxglove_client import TOPICS, FoxgloveClient, serve_pty, start_bridge
from hostframes import PERIOD, stream_bytes
from hostsupport import REPO, RFV_MAIN, Pty, rfv_env, send_paced, wait_for

pytest.importorskip("foxglove", reason="foxglove-sdk (the [live] extra) not installed")
pytest.importorskip("websockets", reason="websockets (the [dev] extra) not installed")


def capture_schemas(tmp_path) -> dict[str, bytes]:
    """Schema bytes per topic of a capture written by rfv.capture.CaptureWriter."""
    from mcap.reader import make_reader

    from rfv.capture import CaptureWriter
    path = tmp_path / "schemas.mcap"
    CaptureWriter(str(path)).close()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    return {ch.topic: summary.schemas[ch.schema_id].data for ch in summary.channels.values()
            if ch.schema_id in summary.schemas}


def test_bridge_serves_every_sample_with_the_capture_schemas(tmp_path):
    client, n, err, rss = serve_pty(6.0)
    assert client.error is None, client.error
    assert client.server_info is not None
    # the advertised channels are the capture's: topic, json encoding, same schema bytes
    schemas = capture_schemas(tmp_path)
    for topic in TOPICS:
        ch = client.channels[topic]
        assert ch["encoding"] == "json" and ch["schemaEncoding"] == "jsonschema"
        assert ch["schema"].encode() == schemas[topic], topic
    tel = client.messages["/rfv/telemetry"]
    assert len(tel) == n == 3000
    rows = [json.loads(p) for _, p, _ in tel]
    props = json.loads(client.channels["/rfv/telemetry"]["schema"])["properties"]
    assert set(rows[0]) == set(props)
    assert [r["seq"] for r in rows[:250]] == list(range(250))  # in order, none lost
    t_board = np.array([r["t_board"] for r in rows])
    assert np.allclose(np.diff(t_board), PERIOD, atol=1e-6)
    # log time = board time on the host clock: evenly spaced at 2 ms
    log_ns = np.array([t for t, _, _ in tel], dtype=np.int64)
    assert np.allclose(np.diff(log_ns), PERIOD * 1e9, atol=1e3)
    # delivered as they came: 3000 samples over about 6 s of receiving at the client
    recv = np.array([r for _, _, r in tel])
    rate = (n - 1) / (recv[-1] - recv[0])
    assert 400 < rate < 700, rate
    assert len(client.messages["/rfv/status"]) == n // 250
    assert f"{n + n // 250} frames, 0 CRC failures, 0 frames lost" in err
    # memory: after the first second, no growth beyond allocator noise (8 MiB)
    assert rss[-1] - rss[0] < 8 * 1024, rss


def test_listen_address_and_port_in_use(tmp_path):
    from rfv.errors import RfvError
    from rfv.live.foxglove_server import listen_address
    assert listen_address(None) == ("127.0.0.1", 8765)
    assert listen_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert listen_address(":9001") == ("127.0.0.1", 9001)
    assert listen_address("9002") == ("127.0.0.1", 9002)
    assert listen_address("[::1]:9003") == ("::1", 9003)
    with pytest.raises(RfvError):
        listen_address("host:http")
    pty, other = Pty(), Pty()
    pty.release_slave()
    other.release_slave()
    proc, url = start_bridge(pty.name)
    try:
        used = url.rsplit(":", 1)[1]
        r = subprocess.run([sys.executable, "-c", RFV_MAIN, "bridge", "--port", other.name, "--listen",
                            f"127.0.0.1:{used}"], capture_output=True, text=True, env=rfv_env(),
                           cwd=REPO, timeout=60)
    finally:
        proc.terminate()
        proc.communicate(timeout=30)
        pty.close()
        other.close()
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"rfv bridge: cannot serve Foxglove on 127.0.0.1:{used}")


def test_live_window_serves_foxglove_too(tmp_path):
    """`rfv live --foxglove`: the window and a Foxglove client see the same samples, and the
    capture records them as well."""
    pty = Pty()
    pty.release_slave()
    out = tmp_path / "live.mcap"
    proc = subprocess.Popen([sys.executable, "-c", RFV_MAIN, "live", "--port", pty.name, "--foxglove",
                             "127.0.0.1:0", "--record", str(out), "--duration", "60"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=rfv_env(), cwd=REPO)
    try:
        line = proc.stderr.readline()
        assert line.startswith("rfv live: serving Foxglove on ws://127.0.0.1:"), line
        client = FoxgloveClient(line.split(" on ", 1)[1].strip(), ["/rfv/telemetry", "/rfv/status"])
        assert client.ready.wait(60) and client.error is None, client.error
        send_paced(pty.master, stream_bytes(1000, status_every=250))
        wait_for(lambda: client.count("/rfv/telemetry") >= 1000, 60, "samples at the client")
        client.close()
        proc.terminate()
        stdout, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        pty.close()
    assert proc.returncode == 143, err  # SIGTERM: the window closed, the command ended early
    assert client.count("/rfv/telemetry") == 1000 and client.count("/rfv/status") == 4
    assert "1004 frames, 0 CRC failures, 0 frames lost" in stdout
    from rfv.capture import read_capture
    assert read_capture(out).counts["/rfv/telemetry"] == 1000
