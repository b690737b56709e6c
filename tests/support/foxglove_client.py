"""A minimal Foxglove WebSocket protocol client for tests: reads the server's advertisements,
subscribes to channels, collects binary message data. It offers both subprotocols the Foxglove
app speaks: foxglove.sdk.v1 (what foxglove-sdk 0.30 servers accept) and its predecessor
foxglove.websocket.v1, whose JSON and binary messages used here are the same.

Message data (server -> client, binary): opcode 0x01, subscription id (uint32 LE), log time
(uint64 LE, ns), payload.
"""

from __future__ import annotations

import asyncio
import gc
import json
import struct
import subprocess
import sys
import threading
import time

from hostframes import PERIOD, stream_bytes
from hostsupport import REPO, RFV_MAIN, Pty, rfv_env, send_paced, wait_for

SUBPROTOCOLS = ("foxglove.sdk.v1", "foxglove.websocket.v1")
MESSAGE_DATA = 0x01
TOPICS = ["/rfv/telemetry", "/rfv/status", "/rfv/link", "/rfv/ack", "/rfv/config"]


class FoxgloveClient:
    """Connects in a background thread; `channels` (topic -> advertised channel) once
    `ready` is set; `messages[topic]` = [(log_time_ns, payload bytes, receive monotonic s)]."""

    def __init__(self, url: str, topics: list[str] | None = None):
        self.url = url
        self.want = topics
        self.channels: dict[str, dict] = {}
        self.server_info: dict | None = None
        self.subprotocol: str | None = None
        self.messages: dict[str, list] = {}
        self.ready = threading.Event()
        self.error: BaseException | None = None
        self._stop = threading.Event()
        gc.collect()  # on this (main) thread: Qt objects of earlier tests must not die on ours
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # reported to the test
            self.error = exc
            self.ready.set()

    async def _main(self) -> None:
        import websockets

        async with websockets.connect(self.url, subprotocols=list(SUBPROTOCOLS), max_size=None) as ws:
            assert ws.subprotocol in SUBPROTOCOLS, ws.subprotocol
            self.subprotocol = ws.subprotocol
            by_sub: dict[int, str] = {}
            while not self._stop.is_set():
                try:
                    msg = await asyncio.wait_for(ws.recv(), timeout=0.2)
                except asyncio.TimeoutError:
                    continue
                if isinstance(msg, str):
                    obj = json.loads(msg)
                    if obj.get("op") == "serverInfo":
                        self.server_info = obj
                    elif obj.get("op") == "advertise":
                        subs = []
                        for ch in obj["channels"]:
                            self.channels[ch["topic"]] = ch
                            if self.want is None or ch["topic"] in self.want:
                                sub_id = len(by_sub) + 1
                                by_sub[sub_id] = ch["topic"]
                                self.messages.setdefault(ch["topic"], [])
                                subs.append({"id": sub_id, "channelId": ch["id"]})
                        if subs:
                            await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                        if self.want is None or all(t in self.channels for t in self.want):
                            await asyncio.sleep(0.2)  # the server has taken the subscriptions
                            self.ready.set()
                    continue
                if msg[0] != MESSAGE_DATA:
                    continue
                sub_id, log_ns = struct.unpack_from("<IQ", msg, 1)
                self.messages[by_sub[sub_id]].append((log_ns, bytes(msg[13:]), time.monotonic()))

    def count(self, topic: str) -> int:
        return len(self.messages.get(topic, ()))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10)


def rss_kib(pid: int) -> int:
    with open(f"/proc/{pid}/status") as f:
        return int(next(ln for ln in f if ln.startswith("VmRSS:")).split()[1])


def start_bridge(port: str):
    """`rfv bridge --port PORT` on a free local port; (process, ws:// URL it prints first)."""
    proc = subprocess.Popen([sys.executable, "-c", RFV_MAIN, "bridge", "--port", port, "--listen",
                             "127.0.0.1:0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=rfv_env(), cwd=REPO)
    url = proc.stdout.readline().strip()
    if not url.startswith("ws://"):
        proc.kill()
        raise AssertionError(proc.communicate()[1])
    return proc, url


def serve_pty(seconds: float, rss_every_s: float = 0.5):
    """`rfv bridge` on a pty fed `seconds` of 500 frames/s (a Status every 250) while a client
    subscribes to TOPICS. Returns (client, telemetry frames sent, the bridge's stderr, its RSS
    [KiB] sampled every `rss_every_s` of sending from the second second on, then at the end)."""
    pty = Pty()
    pty.release_slave()  # the bridge refuses a port another program holds open
    proc, url = start_bridge(pty.name)
    client = FoxgloveClient(url, TOPICS)
    try:
        assert client.ready.wait(60), "no advertisement"
        assert client.error is None, client.error
        n = int(seconds / PERIOD)
        data = stream_bytes(n, status_every=250)
        piece = int(round(rss_every_s / PERIOD)) * 32
        rss = []
        for k in range(0, len(data), piece):  # paced at 500 frames/s
            send_paced(pty.master, data[k:k + piece])
            if k * PERIOD / 32 >= 1.0:
                rss.append(rss_kib(proc.pid))
        wait_for(lambda: client.count("/rfv/telemetry") >= n, 60, "all samples at the client")
        rss.append(rss_kib(proc.pid))
    finally:
        client.close()
        proc.terminate()
        _, err = proc.communicate(timeout=30)
        pty.close()
    assert proc.returncode == 0, err
    return client, n, err, rss
