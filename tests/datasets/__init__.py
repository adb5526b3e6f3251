"""Helpers for the datasets tests: a local HTTP server (Range, ETag/If-Range, failing mid-transfer on demand) and
builders of small archives in the formats of the public originals (UCI zips, GitHub repository archives)."""

from __future__ import annotations

import email.utils
import hashlib
import io
import socket
import threading
import urllib.parse
import zipfile
from collections.abc import Mapping
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path


def zip_bytes(members: Mapping[str, bytes | str]) -> bytes:
    """A zip archive (deflated) holding ``{member path: content}``."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data.encode() if isinstance(data, str) else data)
    return buf.getvalue()


def github_archive(repo_name: str, commit: str, members: Mapping[str, bytes | str]) -> bytes:
    """A GitHub repository archive: every member under the top folder ``<repo>-<commit>/``."""
    return zip_bytes({f"{repo_name}-{commit}/{k}": v for k, v in members.items()})


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _http_date(seconds: int) -> str:
    """An HTTP date ``seconds`` after 2000-01-01 (a Last-Modified that differs when the content does)."""
    return email.utils.formatdate(946684800 + seconds, usegmt=True)


class ArchiveServer:
    """A threaded HTTP server on 127.0.0.1 serving ``files`` (``{name: bytes}``) at ``/<name>``.

    Supports ``Range: bytes=N-`` (206 + Content-Range; 416 past the end), ``ETag`` and ``If-Range``.
    ``fail_after[name] = n`` makes the next response for ``name`` send only ``n`` body bytes and drop the
    connection (one-shot). ``no_range = True`` ignores Range headers (always 200). ``validators``: ``"etag"``
    (an ETag of the content), ``"last-modified"`` (a Last-Modified of the content), ``"none"`` (neither: Range is
    still honoured, If-Range never matches) or ``"fixed"`` (the same ETag whatever the content: a lying server).
    ``requests`` logs ``(path, headers)`` of every request.
    """

    def __init__(self) -> None:
        self.files: dict[str, bytes] = {}
        self.fail_after: dict[str, int] = {}
        self.no_range = False
        self.validators = "etag"
        self.requests: list[tuple[str, dict[str, str]]] = []
        server = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, *args: object) -> None:  # quiet
                pass

            def do_GET(self) -> None:
                name = urllib.parse.unquote(urllib.parse.urlparse(self.path).path).lstrip("/")
                server.requests.append((name, dict(self.headers.items())))
                if name not in server.files:
                    self.send_error(404)
                    return
                data = server.files[name]
                digest = hashlib.sha256(data).hexdigest()
                validator = {"etag": f'"{digest[:16]}"', "fixed": '"v1"', "none": None,
                             "last-modified": _http_date(int(digest[:12], 16) % 10**9)}[
                                 server.validators]
                start = 0
                rng = self.headers.get("Range")
                if_range = self.headers.get("If-Range")
                if rng and not server.no_range and (if_range is None or if_range == validator):
                    start = int(rng.split("=", 1)[1].split("-", 1)[0])
                    if start >= len(data):
                        self.send_response(416)
                        self.send_header("Content-Range", f"bytes */{len(data)}")
                        self.send_header("Content-Length", "0")
                        self.end_headers()
                        return
                    self.send_response(206)
                    self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
                else:
                    self.send_response(200)
                self.send_header("Content-Length", str(len(data) - start))
                if validator is not None:
                    self.send_header("Last-Modified" if server.validators == "last-modified" else "ETag", validator)
                self.send_header("Accept-Ranges", "bytes")
                self.end_headers()
                body = data[start:]
                cut = server.fail_after.pop(name, None)
                if cut is not None:
                    self.wfile.write(body[:cut])
                    self.wfile.flush()
                    self.close_connection = True
                    try:
                        self.connection.shutdown(socket.SHUT_RDWR)
                    except OSError:
                        pass
                    return
                self.wfile.write(body)

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.05},
                                       daemon=True)

    @property
    def base_url(self) -> str:
        host, port = self.httpd.server_address[:2]
        return f"http://{host}:{port}"

    def url(self, name: str) -> str:
        return f"{self.base_url}/{urllib.parse.quote(name)}"

    def __enter__(self) -> ArchiveServer:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


def dsads_uci_zip(activities=(1, 9), subjects=(1, 2), segments=(1, 2), *, top: str = "") -> bytes:
    """A UCI-style DSADS zip: ``data/aXX/pY/sZZ.txt`` (2 rows of 45 values each), plus files a fetch drops."""
    members: dict[str, bytes | str] = {}
    for a in activities:
        for p in subjects:
            for s in segments:
                row = ",".join(f"{(a * 100 + p * 10 + s) / 7 + k:.4f}" for k in range(45))
                members[f"{top}data/a{a:02d}/p{p}/s{s:02d}.txt"] = row + "\n" + row + "\n"
    members[f"{top}extra/notes.txt"] = "not part of the layout"
    return zip_bytes(members)


def tree_files(root: Path) -> dict[str, bytes]:
    """``{relative path: bytes}`` of every file under ``root``."""
    return {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}
