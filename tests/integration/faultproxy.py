"""A fault-injecting HTTP proxy for S3 on 127.0.0.1: one request per connection, some answered 503 or dropped.

Each client connection carries one request (the proxy asks the upstream to close after its
response and relays it to the end). Before forwarding, a seeded draw answers ``503 SlowDown``
(an S3 error document) or closes the connection without answering. Counts are kept per fault.
"""

from __future__ import annotations

import asyncio
import random
import threading
from dataclasses import dataclass, field


@dataclass
class FaultProxy:
    upstream_port: int
    p_503: float = 0.08
    p_drop: float = 0.04
    seed: int = 0
    counts: dict = field(default_factory=lambda: {"requests": 0, "503": 0, "dropped": 0})
    port: int = 0
    enabled: bool = True

    def start(self) -> "FaultProxy":
        self._rng = random.Random(self.seed)
        self._loop = asyncio.new_event_loop()
        ready = threading.Event()

        async def main() -> None:
            self._server = await asyncio.start_server(self._handle, "127.0.0.1", 0)
            self.port = self._server.sockets[0].getsockname()[1]
            ready.set()
            async with self._server:
                await self._server.serve_forever()

        self._thread = threading.Thread(target=lambda: self._loop.run_until_complete(main()), daemon=True)
        self._thread.start()
        ready.wait(10)
        return self

    def stop(self) -> None:
        self._loop.call_soon_threadsafe(self._server.close)
        self._thread.join(timeout=5)

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            head = await reader.readuntil(b"\r\n\r\n")
            lines = head.split(b"\r\n")
            length = 0
            kept = [lines[0]]
            for line in lines[1:]:
                if not line:
                    continue
                name = line.split(b":", 1)[0].strip().lower()
                if name == b"content-length":
                    length = int(line.split(b":", 1)[1])
                if name in {b"connection", b"keep-alive"}:
                    continue
                kept.append(line)
            body = await reader.readexactly(length) if length else b""
            self.counts["requests"] += 1
            draw = self._rng.random()
            if self.enabled and draw < self.p_503:
                self.counts["503"] += 1
                body503 = b"<Error><Code>SlowDown</Code><Message>injected</Message></Error>"
                writer.write(b"HTTP/1.1 503 Service Unavailable\r\nContent-Type: application/xml\r\nConnection: close\r\n"
                             + f"Content-Length: {len(body503)}\r\n\r\n".encode() + body503)
                await writer.drain()
                return
            if self.enabled and draw < self.p_503 + self.p_drop:
                self.counts["dropped"] += 1
                return  # closed in finally: no answer at all
            up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.upstream_port)
            up_writer.write(b"\r\n".join(kept) + b"\r\nConnection: close\r\n\r\n" + body)
            await up_writer.drain()
            while chunk := await up_reader.read(65536):
                writer.write(chunk)
                await writer.drain()
            up_writer.close()
        except (asyncio.IncompleteReadError, ConnectionError, ValueError):
            pass
        finally:
            writer.close()
