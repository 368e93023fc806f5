#!/usr/bin/env python3
"""A static file server with HTTP Range support, for bench/http_open.sh only (the tests use their
own, tests/support/HttpServer). Listens on 127.0.0.1 on a port the OS picks and prints it on its
first line; GET /__bytes answers the body bytes served so far (ranges and whole files).
With --faults (bench/soak_stream.sh), every 97th range request is answered 503 and every 89th
sends half its body and drops the connection (a client retries both); GET /__faults answers how
many were injected.

    bench/range_server.py DIR [--faults]
"""
import http.server
import os
import re
import sys
import threading

ROOT = os.path.abspath(sys.argv[1])
FAULTS = "--faults" in sys.argv[2:]
served = 0
ranges = 0
faults = 0
lock = threading.Lock()


class Handler(http.server.BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"  # keep-alive: the client reuses its connections
    # Headers and body go out in separate writes: without this, delayed ACKs hold each response
    # back 40 ms.
    disable_nagle_algorithm = True

    def log_message(self, *args):
        pass

    def send_body(self, status, headers, body):
        global served
        self.send_response(status)
        for k, v in headers.items():
            self.send_header(k, v)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)
            with lock:
                served += len(body)

    def do_HEAD(self):
        self.do_GET()

    def do_GET(self):
        if self.path in ("/__bytes", "/__faults"):
            with lock:
                n = served if self.path == "/__bytes" else faults
            body = str(n).encode()
            self.send_response(200)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)
            return
        # Links in ROOT are served (the bench links the files it serves); ".." is not.
        path = os.path.normpath(os.path.join(ROOT, self.path.lstrip("/")))
        if not path.startswith(ROOT + os.sep) or not os.path.isfile(path):
            self.send_body(404, {}, b"")
            return
        size = os.path.getsize(path)
        m = re.fullmatch(r"bytes=(\d+)-(\d*)", self.headers.get("Range", ""))
        with open(path, "rb") as f:
            if not m:
                self.send_body(200, {"Accept-Ranges": "bytes"}, f.read())
                return
            first = int(m.group(1))
            last = min(int(m.group(2)) if m.group(2) else size - 1, size - 1)
            if first >= size or last < first:
                self.send_body(416, {"Content-Range": f"bytes */{size}"}, b"")
                return
            f.seek(first)
            body = f.read(last - first + 1)
        if FAULTS and self.fault(size, first, last, body):
            return
        self.send_body(206, {"Content-Range": f"bytes {first}-{last}/{size}",
                             "Accept-Ranges": "bytes", "ETag": f'"{size}"'}, body)

    def fault(self, size, first, last, body):
        """Injects this request's fault, if it has one; True when it did."""
        global ranges, faults
        with lock:
            ranges += 1
            n = ranges
            kind = "503" if n % 97 == 0 else "drop" if n % 89 == 0 and len(body) > 1 else None
            if kind:
                faults += 1
        if kind == "503":
            self.send_body(503, {}, b"")
        elif kind == "drop":
            self.send_response(206)
            self.send_header("Content-Range", f"bytes {first}-{last}/{size}")
            self.send_header("ETag", f'"{size}"')
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body[: len(body) // 2])
            self.wfile.flush()
            self.close_connection = True
            self.connection.shutdown(2)
        return kind is not None


server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
print(server.server_address[1], flush=True)
server.serve_forever()
