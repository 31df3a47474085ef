"""A Foxglove WebSocket client (protocol foxglove.sdk.v1, the SDK's version of foxglove.websocket.v1), for the tests:
not a mock, the real protocol.

Connects, reads ``serverInfo`` and ``advertise``, subscribes to channels, and receives ``messageData``
frames (opcode 0x01: subscription id uint32, log time uint64, payload); decodes a payload with the schema
the server advertised (a ``ros2msg`` definition, parsed by ``rosbags``, which is not this project's code).
"""
from __future__ import annotations

import json
import struct
import time
from collections.abc import Callable
from typing import Any

from websockets.sync.client import connect

SUBPROTOCOL = "foxglove.sdk.v1"  # what foxglove-sdk 0.30 accepts (the successor of foxglove.websocket.v1)


class FoxgloveClient:
    def __init__(self, url: str, timeout_s: float = 20.0, alive: Callable[[], bool] | None = None) -> None:
        """Connect, retrying for ``timeout_s`` while the server is not listening yet; ``alive`` (the server's
        process is running) ends the wait at once when it returns False."""
        end = time.monotonic() + timeout_s
        while True:
            try:
                self.ws = connect(url, subprotocols=[SUBPROTOCOL], open_timeout=5, max_size=None)
                break
            except OSError:
                if time.monotonic() > end or (alive is not None and not alive()):
                    raise
                time.sleep(0.2)
        self.server_info: dict[str, Any] | None = None
        self.channels: dict[str, dict[str, Any]] = {}  # topic -> advertised channel
        self._subs: dict[int, str] = {}

    def read_until_advertised(self, topics: list[str], timeout_s: float = 20.0) -> None:
        end = time.monotonic() + timeout_s
        while not all(t in self.channels for t in topics):
            left = end - time.monotonic()
            if left <= 0:
                raise AssertionError(f"not advertised: {[t for t in topics if t not in self.channels]}")
            self._handle(self.ws.recv(timeout=left))

    def _handle(self, frame: str | bytes) -> tuple[str, int, bytes] | None:
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg.get("op") == "serverInfo":
                self.server_info = msg
            elif msg.get("op") == "advertise":
                for ch in msg["channels"]:
                    self.channels[ch["topic"]] = ch
            return None
        if frame[0] == 0x01:  # messageData
            sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
            return self._subs.get(sub_id, "?"), log_time, bytes(frame[13:])
        return None

    def subscribe(self, topics: list[str]) -> None:
        subs = []
        for i, t in enumerate(topics, start=len(self._subs) + 1):
            self._subs[i] = t
            subs.append({"id": i, "channelId": self.channels[t]["id"]})
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def receive(self, n: int, timeout_s: float = 20.0) -> list[tuple[str, int, bytes]]:
        out: list[tuple[str, int, bytes]] = []
        end = time.monotonic() + timeout_s
        while len(out) < n:
            left = end - time.monotonic()
            if left <= 0:
                break
            got = self._handle(self.ws.recv(timeout=left))
            if got is not None:
                out.append(got)
        return out

    def decode(self, topic: str, payload: bytes) -> Any:
        """Decode with the advertised schema (ros2msg text parsed by rosbags into a fresh type store)."""
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        ch = self.channels[topic]
        assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg", ch
        name = ch["schemaName"]
        store = get_typestore(Stores.EMPTY)
        text = ch["schema"]
        parts = text.split("=" * 80 + "\n")
        types = get_types_from_msg(parts[0], name)
        for part in parts[1:]:
            head, _, body = part.partition("\n")
            sub = head.removeprefix("MSG: ").strip()
            if "/msg/" not in sub:
                sub = sub.replace("/", "/msg/", 1)
            types.update(get_types_from_msg(body, sub))
        store.register(types)
        return store.deserialize_cdr(payload, name)

    def close(self) -> None:
        self.ws.close()
