#!/usr/bin/env python3
"""Drives `nurse-ctl ui` through its API as a script does (docs/ui.md), for the installed
package's test (scripts/test-package): homes the arm at its mark when it is not homed, opens
the live channel and answers its samples (the dead man), starts a run, and prints the run's
result (the `ended` event's JSON) once it ends. With --term PID the server is sent SIGTERM
once the run moves (the smooth stop).

Usage: ui-run.py BASE_URL TOKEN [--term PID]   (BASE_URL: http://127.0.0.1:PORT)
Standard library only: the test root has no Python packages of its own.
"""
import base64
import http.client
import json
import os
import signal
import socket
import struct
import sys
import time
import urllib.parse

# A short figure-eight (as tests/ui_api.rs's): 4 s per repetition, well inside the workspace.
RUN = {"exercise": "figure-eight", "scale": 0.6, "duration_s": 4.0}
ALIVE_EVERY_S = 0.2


class Api:
    def __init__(self, base, token):
        url = urllib.parse.urlsplit(base)
        self.host, self.port, self.token = url.hostname, url.port, token

    def call(self, method, path, body=None):
        conn = http.client.HTTPConnection(self.host, self.port, timeout=60)
        headers = {"Authorization": f"Bearer {self.token}"}
        data = None
        if body is not None:
            data = json.dumps(body)
            headers["Content-Type"] = "application/json"
        conn.request(method, path, body=data, headers=headers)
        reply = conn.getresponse()
        text = reply.read()
        conn.close()
        return reply.status, (json.loads(text) if text else None)


class Live:
    """The live channel: a WebSocket client, text frames only."""

    def __init__(self, api):
        self.sock = socket.create_connection((api.host, api.port), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (
            f"GET /api/live HTTP/1.1\r\nHost: {api.host}:{api.port}\r\n"
            "Upgrade: websocket\r\nConnection: Upgrade\r\n"
            f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
            f"Authorization: Bearer {api.token}\r\n\r\n"
        )
        self.sock.sendall(request.encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self.buf += self._chunk()
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        status = head.split(b"\r\n", 1)[0]
        if b" 101 " not in status:
            sys.exit(f"ui-run: the live channel did not open: {status.decode()}")

    def _chunk(self):
        chunk = self.sock.recv(65536)
        if not chunk:
            raise EOFError("the live channel closed")
        return chunk

    def _take(self, n):
        while len(self.buf) < n:
            self.buf += self._chunk()
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self):
        """The next text message, as JSON (None for a control frame)."""
        b0, b1 = self._take(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack(">H", self._take(2))[0]
        elif n == 127:
            n = struct.unpack(">Q", self._take(8))[0]
        payload = self._take(n)
        opcode = b0 & 0x0F
        if opcode == 8:
            raise EOFError("the live channel closed")
        if opcode == 9:
            self._send(0xA, payload)
            return None
        return json.loads(payload) if opcode == 1 else None

    def _send(self, opcode, data):
        mask = os.urandom(4)
        n = len(data)
        head = bytes([0x80 | opcode])
        head += bytes([0x80 | n]) if n < 126 else bytes([0x80 | 126]) + struct.pack(">H", n)
        self.sock.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def send(self, message):
        self._send(1, json.dumps(message).encode())


def main():
    if len(sys.argv) not in (3, 5):
        sys.exit(__doc__)
    api = Api(sys.argv[1], sys.argv[2])
    term = int(sys.argv[4]) if len(sys.argv) == 5 and sys.argv[3] == "--term" else None
    status, device = api.call("GET", "/api/device")
    if status != 200:
        sys.exit(f"ui-run: GET /api/device: {status} {device}")
    if not device["homing"]["homed"]:
        body = {"at_mark": True, "commission": not device["homing"]["commissioned"]}
        status, homed = api.call("POST", "/api/home", body)
        if status != 200:
            sys.exit(f"ui-run: POST /api/home: {status} {homed}")
    live = Live(api)
    status, started = api.call("POST", "/api/runs", RUN)
    if status != 202:
        sys.exit(f"ui-run: POST /api/runs: {status} {started}")
    last_alive = 0.0
    samples = 0
    while True:
        event = live.recv()
        if event is None:
            continue
        if event.get("type") == "sample":
            samples += 1
            now = time.monotonic()
            if now - last_alive >= ALIVE_EVERY_S:
                live.send({"type": "alive"})
                last_alive = now
            # Once the arm moves along the exercise: the smooth stop of SIGTERM.
            if term is not None and event.get("phase") == "exercise":
                os.kill(term, signal.SIGTERM)
                term = None
        elif event.get("type") == "ended":
            result = event.get("result") or {"error": event.get("error")}
            result["samples_seen"] = samples
            print(json.dumps(result))
            return


if __name__ == "__main__":
    main()
