"""A Foxglove WebSocket protocol client for the tests, and starting `ptz sim --view` for them
(subprotocol ``foxglove.sdk.v1``, the one the
foxglove-sdk server speaks): it subscribes to every advertised channel and decodes each message with the
schema the server advertised (protobuf: the FileDescriptorSet; json: plain JSON), and a client that
subscribes and then never reads."""

from __future__ import annotations

import base64
import json
import os
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect as ws_connect

from ptz_testing import REPO_ROOT, RosHarness, wait_until

SCRIPT = REPO_ROOT / "scripts" / "ptz_network.py"
SUBPROTOCOL = "foxglove.sdk.v1"
OP_MESSAGE_DATA = 0x01


def protobuf_decoder(schema_name: str, schema_b64: str) -> Callable[[bytes], Any]:
    """A decoder of one protobuf schema as the server advertises it (base64 FileDescriptorSet)."""
    fds = descriptor_pb2.FileDescriptorSet.FromString(base64.b64decode(schema_b64))
    pool = descriptor_pool.DescriptorPool()
    for f in fds.file:
        pool.Add(f)
    cls = message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))
    return cls.FromString


def decoder(channel: dict[str, Any]) -> Callable[[bytes], Any]:
    """The decoder of an advertised channel (ValueError for an encoding the view does not use)."""
    if channel["encoding"] == "protobuf":
        assert channel.get("schemaEncoding") == "protobuf", channel
        return protobuf_decoder(channel["schemaName"], channel["schema"])
    if channel["encoding"] == "json":
        return lambda b: json.loads(b.decode())
    raise ValueError(f"unexpected encoding {channel['encoding']!r} of {channel['topic']}")


@dataclass
class Received:
    topic: str
    log_time_ns: int
    message: Any


@dataclass
class FoxgloveClient:
    """Connects, subscribes to every channel as it is advertised, decodes in a background thread."""

    url: str
    channels: dict[int, dict[str, Any]] = field(default_factory=dict)  # channel id -> advertisement
    messages: list[Received] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    server_info: dict[str, Any] = field(default_factory=dict)
    statuses: list[dict[str, Any]] = field(default_factory=list)  # the server's status messages

    def __post_init__(self) -> None:
        # entered as websockets 17 wants (it warns otherwise); close() leaves it
        self.ws = ws_connect(
            self.url,
            subprotocols=[SUBPROTOCOL],
            open_timeout=10,  # type: ignore[arg-type]
            max_size=None,
        ).__enter__()
        self._subs: dict[int, int] = {}  # subscription id -> channel id
        self._next_sid = 0
        self._decoders: dict[int, Callable[[bytes], Any]] = {}
        self._lock = threading.Lock()
        self._stop = False
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while not self._stop:
                try:
                    frame = self.ws.recv(timeout=0.5)
                except TimeoutError:
                    continue
                if isinstance(frame, str):
                    self._on_text(json.loads(frame))
                else:
                    self._on_binary(frame)
        except ConnectionClosed:
            pass

    def _on_text(self, msg: dict[str, Any]) -> None:
        if msg["op"] == "serverInfo":
            self.server_info = msg
        elif msg["op"] == "status":
            self.statuses.append(msg)
            self._resubscribe(str(msg.get("message", "")))
        elif msg["op"] == "advertise":
            subs = []
            with self._lock:
                for ch in msg["channels"]:
                    self.channels[ch["id"]] = ch
                    try:
                        self._decoders[ch["id"]] = decoder(ch)
                    except Exception as exc:  # noqa: BLE001 - recorded, asserted by the test
                        self.errors.append(f"{ch['topic']}: no decoder: {exc!r}")
                        continue
                    self._next_sid += 1
                    self._subs[self._next_sid] = ch["id"]
                    subs.append({"id": self._next_sid, "channelId": ch["id"]})
            if subs:
                self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def _resubscribe(self, status: str) -> None:
        """foxglove-sdk 0.30 may refuse a subscription sent right after the advertisement of a channel it
        was just creating ("Unknown channel ID: N") although the channel is there: subscribe again."""
        m = re.fullmatch(r"Unknown channel ID: (\d+)", status)
        if m is None:
            return
        cid = int(m.group(1))
        with self._lock:
            if cid not in self.channels or cid not in self._decoders:
                return
            for sid in [k for k, v in self._subs.items() if v == cid]:
                del self._subs[sid]
            self._next_sid += 1
            self._subs[self._next_sid] = cid
            sub = {"id": self._next_sid, "channelId": cid}
        time.sleep(0.1)
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": [sub]}))

    def _on_binary(self, frame: bytes) -> None:
        if frame[0] != OP_MESSAGE_DATA:
            return
        sid, log_time = struct.unpack_from("<IQ", frame, 1)
        with self._lock:
            cid = self._subs.get(sid)
            if cid is None:
                return
            topic = self.channels[cid]["topic"]
            try:
                decoded = self._decoders[cid](frame[13:])
            except Exception as exc:  # noqa: BLE001 - a message that does not decode with its schema
                self.errors.append(f"{topic}: does not decode: {exc!r}")
                return
            self.messages.append(Received(topic, log_time, decoded))

    @property
    def thread_id(self) -> int | None:
        """The reading thread's native id (e.g. to renice it)."""
        return self._thread.native_id

    def topics(self) -> set[str]:
        with self._lock:
            return {c["topic"] for c in self.channels.values()}

    def received(self, topic: str) -> list[Received]:
        with self._lock:
            return [m for m in self.messages if m.topic == topic]

    def close(self) -> None:
        self._stop = True
        self.ws.close()
        self._thread.join(timeout=5.0)


def _read_frame(s: socket.socket) -> tuple[int, bytes]:
    """One unmasked server frame: (opcode, payload)."""

    def exactly(n: int) -> bytes:
        buf = b""
        while len(buf) < n:
            chunk = s.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("closed")
            buf += chunk
        return buf

    b0, b1 = exactly(2)
    n = b1 & 0x7F
    if n == 126:
        n = struct.unpack(">H", exactly(2))[0]
    elif n == 127:
        n = struct.unpack(">Q", exactly(8))[0]
    return b0 & 0x0F, exactly(n)


def _send_text(s: socket.socket, text: str) -> None:
    """One masked client text frame."""
    data = text.encode()
    n = len(data)
    size = (
        bytes([0x80 | n])
        if n < 126
        else bytes([0x80 | 126]) + struct.pack(">H", n)
        if n < 65536
        else bytes([0x80 | 127]) + struct.pack(">Q", n)
    )
    mask = b"\x01\x02\x03\x04"
    s.sendall(bytes([0x81]) + size + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))


def stalled_client(port: int, host: str = "127.0.0.1", listen_s: float = 3.0) -> socket.socket:
    """A client that upgrades, subscribes to every channel advertised within `listen_s`, and then never
    reads again: its socket's receive buffer (kept small) fills and the server's writes to it block."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.settimeout(10)
    s.connect((host, port))
    s.sendall(
        (
            f"GET / HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n"
            f"Sec-WebSocket-Protocol: {SUBPROTOCOL}\r\n\r\n"
        ).encode()
    )
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    assert head.startswith(b"HTTP/1.1 101"), head
    ids: list[int] = []
    deadline = time.monotonic() + listen_s
    while (left := deadline - time.monotonic()) > 0:
        s.settimeout(left)
        try:
            op, payload = _read_frame(s)
        except TimeoutError:
            break
        if op == 0x1:
            msg = json.loads(payload)
            if msg.get("op") == "advertise":
                ids += [c["id"] for c in msg["channels"]]
    _send_text(
        s,
        json.dumps(
            {"op": "subscribe", "subscriptions": [{"id": k + 1, "channelId": c} for k, c in enumerate(ids)]}
        ),
    )
    return s


# ---------------------------------------------------------------- a graph with the view, for the tests
def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def connect(port: int, proc: subprocess.Popen, log: Path, timeout_s: float = 120.0) -> FoxgloveClient:
    """A client of the view's server once it listens (the orchestrator still running)."""

    def attempt() -> FoxgloveClient | None:
        assert proc.poll() is None, log.read_text()
        try:
            return FoxgloveClient(f"ws://127.0.0.1:{port}")
        except OSError:
            return None

    return wait_until(attempt, timeout_s, "the view's server to listen", poll_s=0.5)


def start_sim(ros: RosHarness, run_dir: Path, *args: str) -> tuple[subprocess.Popen, Path]:
    """`ptz sim ARGS` with the view at normal CPU priority: these tests check what the view serves, and
    at its default niceness a loaded CI machine starves it (by design: the picture lags, not the graph;
    bench/bench_view.py measures that side)."""
    log = run_dir / "orchestrator.log"
    proc = subprocess.Popen(
        [sys.executable, str(SCRIPT), "sim", "--quiet", "--run-dir", str(run_dir / "run"),
         "--set", "view.niceness=0", *args],
        env=ros.env,
        stdout=open(log, "w"),  # noqa: SIM115 - the file outlives this function, as the process does
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    return proc, log


def stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
