"""The browser annotator's server: one static page and a small JSON API, on 127.0.0.1 only.

Built on the standard library's :mod:`http.server`. Its security rules:

- it binds 127.0.0.1 and refuses any other address;
- every request carries a random token (``?token=`` for the page and its
  assets, the ``X-Rliac-Token`` header for the API), compared with
  :func:`hmac.compare_digest`; a request without it gets 403;
- a fixed table of routes: frames are addressed by their index in the
  annotation file, never by a path, so nothing outside the package's three
  static files and the dataset's frames can be read;
- the ``Host`` header must name 127.0.0.1 or localhost at the server's port
  (DNS rebinding);
- writes (POST) must be same-origin (``Origin`` and ``Sec-Fetch-Site``
  checked when the browser sends them), carry the header token and a JSON
  body of a declared, bounded length;
- every answer carries a strict Content-Security-Policy (scripts, styles,
  images and requests from the server itself only; no inline code), no
  referrer (the token is in the URL) and no caching;
- the annotation file is locked (:func:`~rliac_data.annotations.file.editing`),
  so a second server on the same file is refused.

Routes::

    GET  /?token=T                     the page
    GET  /annotator.js|.css?token=T    its script and style
    GET  /api/state                    dataset, frames and their statuses, where to start
    GET  /api/frames/<i>               one frame: status, boxes, area, masks (RLE counts)
    GET  /api/frames/<i>/image         its RGB image (PNG)
    GET  /api/frames/<i>/superpixels   SEEDS labels, coarse then fine (HxW uint16 LE each)
    POST /api/frames/<i>               save the frame's masks, boxes, area, status
    POST /api/frames/<i>/grabcut       GrabCut in a box -> salient pixels (RLE counts)
    POST /api/frames/<i>/boxes         boxes of the connected components of a mask

Masks travel as uncompressed COCO RLE (``{"size": [h, w], "counts": [...]}``,
column-major, zeros first), exact and easy to encode in JavaScript.
"""

from __future__ import annotations

import errno
import hmac
import html
import json
import re
import secrets
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

import cv2
import numpy as np

from rliac_data import schema
from rliac_data.annotations import rle
from rliac_data.annotations.bootstrap import (
    MODES,
    Bootstrapper,
    boxes_from_mask,
    grabcut_box,
    superpixel_scales,
)
from rliac_data.annotations.file import (
    AnnotationFile,
    editing,
)
from rliac_data.errors import AnnotationError, RliacError
from rliac_data.frame import Box

#: The only address the server binds.
HOST = "127.0.0.1"
#: Header carrying the token on API requests.
TOKEN_HEADER = "X-Rliac-Token"
#: Content-Security-Policy of every answer.
CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; "
    "connect-src 'self'; base-uri 'none'; form-action 'none'; frame-ancestors 'none'"
)
#: Frames whose superpixels are kept in memory.
SUPERPIXEL_CACHE = 8
#: Statuses a save may set (None keeps the frame's).
SAVE_STATUSES = ("done", "reviewed")

_STATIC = {
    "/": ("annotator.html", "text/html; charset=utf-8"),
    "/annotator.js": ("annotator.js", "text/javascript; charset=utf-8"),
    "/annotator.css": ("annotator.css", "text/css; charset=utf-8"),
}
_FRAME_ROUTE = re.compile(
    r"^/api/frames/(0|[1-9][0-9]{0,8})(?:/(image|superpixels|grabcut|boxes))?$"
)


class _Refused(Exception):
    """An answer other than 200, with its status and message."""

    def __init__(self, status: HTTPStatus, message: str) -> None:
        super().__init__(message)
        self.status = status
        self.message = message


@dataclass(frozen=True)
class _Answer:
    body: bytes
    content_type: str


def _json(obj: Any) -> _Answer:
    return _Answer(json.dumps(obj, separators=(",", ":")).encode(), "application/json")


def _counts(mask: np.ndarray) -> dict[str, Any]:
    """Uncompressed COCO RLE of a boolean mask."""
    h, w = mask.shape
    return {"size": [int(h), int(w)], "counts": rle.runs(mask)}


class AnnotationServer:
    """Serves the annotator for one annotation file and its dataset.

    Args:
        ann: the annotation file (saved to its ``path`` after every edit).
        dataset: its open :class:`~rliac_data.mcap.reader.Dataset`.
        port: TCP port, 0 for any free one.
        host: must be ``127.0.0.1``.
        mode: bootstrap mode used by the GrabCut of drawn boxes (seeded by
            the segmentation in ``seg`` and ``seg+grabcut``).
        who: the annotator's name, written in the history.
        token: the URL token (default: 32 random bytes, URL-safe).

    Use as a context manager: entering takes the file's lock and binds the
    port, :meth:`serve_forever` (or :meth:`start`, in a thread) serves,
    leaving stops and releases both.

    Raises:
        AnnotationError: another address than 127.0.0.1, or a port in use.
        DatasetError: the file is locked by another annotator, or has no path.
    """

    def __init__(
        self,
        ann: AnnotationFile,
        dataset: Any,
        *,
        port: int = 0,
        host: str = HOST,
        mode: str = "seg+grabcut",
        who: str = "annotator",
        token: str | None = None,
    ) -> None:
        if host != HOST:
            msg = f"the annotator binds {HOST} only (it serves your files), not {host!r}"
            raise AnnotationError(msg)
        if not 0 <= int(port) <= 65535:
            msg = f"Expected a port in 0..65535, but got {port}"
            raise AnnotationError(msg)
        if ann.path is None:
            msg = "the annotation file must be saved (have a path) before it is served"
            raise AnnotationError(msg)
        if mode not in MODES:
            msg = f"Expected a bootstrap mode in {MODES}, but got {mode!r}"
            raise AnnotationError(msg)
        self.ann = ann
        self.dataset = dataset
        self.requested_port = int(port)
        self.mode = mode
        self.who = who
        self.token = token or secrets.token_urlsafe(32)
        self.names = list(ann.frames)
        self._lock = threading.RLock()
        self._superpixels: OrderedDict[int, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self._bootstrapper = Bootstrapper(dataset, "seg" if mode == "none" else mode)
        self._httpd: ThreadingHTTPServer | None = None
        self._thread: threading.Thread | None = None
        self._editing: Any = None
        self._static = {
            route: resources.files("rliac_data.annotations").joinpath(name).read_bytes()
            for route, (name, _) in _STATIC.items()
        }
        self.max_body = 8 * ann.dataset.width * ann.dataset.height + 65536

    # -- life ------------------------------------------------------------------------

    def __enter__(self) -> AnnotationServer:
        assert self.ann.path is not None
        self._editing = editing(self.ann.path)
        self._editing.__enter__()
        try:
            self._httpd = ThreadingHTTPServer((HOST, self.requested_port), _handler_for(self))
        except OSError as err:
            self._editing.__exit__(None, None, None)
            self._editing = None
            if err.errno == errno.EADDRINUSE:
                msg = f"port {self.requested_port} is in use; choose another --port (0 = any free port)"
                raise AnnotationError(msg) from err
            msg = f"cannot listen on {HOST}:{self.requested_port} ({err.strerror or err})"
            raise AnnotationError(msg) from err
        self._httpd.daemon_threads = True
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    @property
    def port(self) -> int:
        """The port listened on."""
        if self._httpd is None:
            msg = "the server is not started (use it as a context manager)"
            raise AnnotationError(msg)
        return int(self._httpd.server_address[1])

    @property
    def origin(self) -> str:
        """``http://127.0.0.1:<port>``."""
        return f"http://{HOST}:{self.port}"

    @property
    def url(self) -> str:
        """The page's URL, token included."""
        return f"{self.origin}/?token={self.token}"

    def serve_forever(self) -> None:
        """Serve until :meth:`stop` (or Ctrl-C)."""
        if self._httpd is None:
            self.__enter__()
        assert self._httpd is not None
        self._httpd.serve_forever(poll_interval=0.2)

    def start(self) -> AnnotationServer:
        """Serve in a background thread (tests, benchmarks)."""
        if self._httpd is None:
            self.__enter__()
        self._thread = threading.Thread(target=self.serve_forever, daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        """Stop serving, close the socket, release the file's lock (safe twice)."""
        if self._httpd is not None:
            if self._thread is not None:
                self._httpd.shutdown()
                self._thread.join()
                self._thread = None
            self._httpd.server_close()
            self._httpd = None
        if self._editing is not None:
            self._editing.__exit__(None, None, None)
            self._editing = None

    # -- checks ----------------------------------------------------------------------

    def allowed_hosts(self) -> set[str]:
        """Host header values accepted."""
        return {f"{HOST}:{self.port}", f"localhost:{self.port}"}

    def token_ok(self, given: str | None) -> bool:
        """Whether ``given`` is the token (constant-time comparison)."""
        return given is not None and hmac.compare_digest(given.encode(), self.token.encode())

    # -- pages -----------------------------------------------------------------------

    def static(self, route: str) -> _Answer:
        """The page or one of its assets (the page gets the token in its asset links)."""
        body = self._static[route]
        if route == "/":
            body = body.replace(b"__TOKEN__", html.escape(self.token).encode())
        return _Answer(body, _STATIC[route][1])

    # -- API -------------------------------------------------------------------------

    def index_of(self, text: str) -> int:
        """The frame index of a URL part (``/api/frame/<i>``), refused when out of range."""
        i = int(text)
        if i >= len(self.names):
            raise _Refused(HTTPStatus.NOT_FOUND, f"no frame {i} (the file has {len(self.names)})")
        return i

    def state(self) -> _Answer:
        """The campaign: dataset, frames with statuses, the frame to start at."""
        with self._lock:
            frames = [{"name": n, "status": self.ann.frames[n].status} for n in self.names]
            counts = self.ann.counts()
        start = next(
            (i for i, f in enumerate(frames) if f["status"] not in ("done", "reviewed")), 0
        )
        return _json(
            {
                "dataset": self.ann.dataset.name,
                "file": self.ann.path.name if self.ann.path else "",
                "width": self.ann.dataset.width,
                "height": self.ann.dataset.height,
                "frames": frames,
                "counts": counts,
                "start": start,
                "areas": list(self.dataset.info.areas),
                "who": self.who,
                "mode": self.mode,
            }
        )

    def frame(self, i: int) -> _Answer:
        """One frame's annotation, masks as RLE counts."""
        with self._lock:
            f = self.ann.frames[self.names[i]]
        h, w = self.ann.dataset.height, self.ann.dataset.width
        mask = f.mask()
        salient = np.zeros((h, w), bool) if mask is None else mask == schema.GT_SALIENT
        ignore = np.zeros((h, w), bool) if mask is None else mask == schema.GT_IGNORE
        return _json(
            {
                "index": i,
                "name": f.name,
                "stamp_ns": f.stamp_ns,
                "status": f.status,
                "width": w,
                "height": h,
                "boxes": None if f.boxes is None else [b.to_json() for b in f.boxes],
                "area": f.area,
                "salient": _counts(salient),
                "ignore": _counts(ignore),
                "seconds": sum(
                    e.seconds for e in f.history if not e.action.startswith("bootstrap")
                ),
                "history": [e.to_json() for e in f.history[-5:]],
            }
        )

    def _rgb(self, i: int) -> np.ndarray:
        with self._lock:
            frame = self.dataset.read(self.names[i], fields=("rgb",))
        return frame.need("rgb")

    def image(self, i: int) -> _Answer:
        """The frame's RGB image as PNG."""
        ok, png = cv2.imencode(".png", np.ascontiguousarray(self._rgb(i)[:, :, ::-1]))
        if not ok:
            raise _Refused(HTTPStatus.INTERNAL_SERVER_ERROR, "cannot encode the image")
        return _Answer(png.tobytes(), "image/png")

    def superpixels(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(coarse, fine) SEEDS labels of frame ``i`` (cached)."""
        with self._lock:
            cached = self._superpixels.get(i)
            if cached is not None:
                self._superpixels.move_to_end(i)
                return cached
        labels = superpixel_scales(self._rgb(i))
        with self._lock:
            self._superpixels[i] = labels
            while len(self._superpixels) > SUPERPIXEL_CACHE:
                self._superpixels.popitem(last=False)
        return labels

    def superpixels_answer(self, i: int) -> _Answer:
        """Both label maps, little-endian uint16, coarse first."""
        coarse, fine = self.superpixels(i)
        body = coarse.astype("<u2").tobytes() + fine.astype("<u2").tobytes()
        return _Answer(body, "application/octet-stream")

    def _mask_of(self, obj: Any, what: str) -> np.ndarray:
        h, w = self.ann.dataset.height, self.ann.dataset.width
        if not isinstance(obj, dict):
            raise _Refused(HTTPStatus.BAD_REQUEST, f"expected {what} as an RLE object")
        try:
            mask = rle.decode(obj)
        except RliacError as err:
            raise _Refused(HTTPStatus.BAD_REQUEST, f"{what}: {err}") from err
        if mask.shape != (h, w):
            got = f"{mask.shape[1]}x{mask.shape[0]}"
            raise _Refused(HTTPStatus.BAD_REQUEST, f"{what} of {got}, but the images are {w}x{h}")
        return mask

    def save(self, i: int, body: dict[str, Any]) -> _Answer:
        """Save frame ``i``: masks, boxes, area, status; the file is written at once."""
        salient = self._mask_of(body.get("salient"), "salient mask")
        ignore = (
            None if body.get("ignore") is None else self._mask_of(body["ignore"], "ignore mask")
        )
        mask = np.where(salient, schema.GT_SALIENT, schema.GT_NOT_SALIENT).astype(np.uint8)
        if ignore is not None:
            mask[ignore] = schema.GT_IGNORE
        status = body.get("status")
        if status is not None and status not in SAVE_STATUSES:
            raise _Refused(HTTPStatus.BAD_REQUEST, f"expected a status in {SAVE_STATUSES} or null")
        try:
            raw_boxes = body.get("boxes")
            boxes = None if raw_boxes is None else [Box.from_json(b) for b in raw_boxes]
            seconds = max(0.0, float(body.get("seconds", 0.0)))
        except (RliacError, TypeError, ValueError) as err:
            raise _Refused(HTTPStatus.BAD_REQUEST, f"bad boxes or seconds ({err})") from err
        area = body.get("area")
        if area is not None and (not isinstance(area, str) or len(area) > 200):
            raise _Refused(HTTPStatus.BAD_REQUEST, "expected the area as a short string")
        with self._lock:
            current = self.ann.frames[self.names[i]]
            if status is None:
                status = current.status if current.status != "todo" else "bootstrapped"
            action = "review" if status == "reviewed" else "edit"
            self.ann.put(
                current.with_mask(
                    mask,
                    status=status,
                    who=self.who,
                    seconds=seconds,
                    action=action,
                    boxes=boxes,
                    area=area or None,
                )
            )
            self.ann.save()
            counts = self.ann.counts()
        return _json({"ok": True, "status": status, "counts": counts})

    def grabcut(self, i: int, body: dict[str, Any]) -> _Answer:
        """GrabCut in the box ``body["box"]`` (x0, y0, x1, y1 px) of frame ``i``."""
        box = body.get("box")
        if not (
            isinstance(box, list)
            and len(box) == 4
            and all(isinstance(v, int | float) for v in box)
            and box[2] > box[0]
            and box[3] > box[1]
        ):
            raise _Refused(HTTPStatus.BAD_REQUEST, "expected box as [x0, y0, x1, y1] with x1 > x0")
        with self._lock:
            frame = self.dataset.read(self.names[i], fields=Bootstrapper.FIELDS)
            seg = (
                self._bootstrapper.segmentation(frame)
                if self.mode in ("seg", "seg+grabcut")
                else None
            )
        fg = grabcut_box(frame.need("rgb"), [float(v) for v in box], segmentation=seg)
        return _json({"salient": _counts(fg)})

    def boxes(self, i: int, body: dict[str, Any]) -> _Answer:
        """Boxes of the connected components of the posted salient mask."""
        del i
        salient = self._mask_of(body.get("salient"), "salient mask")
        mask = np.where(salient, schema.GT_SALIENT, 0).astype(np.uint8)
        return _json({"boxes": [b.to_json() for b in boxes_from_mask(mask)]})


def _handler_for(server: AnnotationServer) -> type[BaseHTTPRequestHandler]:
    class Handler(_Handler):
        app = server

    return Handler


class _Handler(BaseHTTPRequestHandler):
    """Routes requests to the :class:`AnnotationServer`, checking every rule first."""

    app: AnnotationServer
    server_version = "rliac-annotator"
    sys_version = ""
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:
        """Quiet: the terminal shows the URL and errors, not every request."""

    def do_GET(self) -> None:
        self._serve("GET")

    def do_POST(self) -> None:
        self._serve("POST")

    def do_PUT(self) -> None:
        self._serve("PUT")

    def do_DELETE(self) -> None:
        self._serve("DELETE")

    def do_HEAD(self) -> None:
        self._serve("HEAD")

    def _serve(self, method: str) -> None:
        start = time.perf_counter()
        try:
            answer = self._route(method)
        except _Refused as refused:
            self.close_connection = True  # an unread body must not be taken for a request
            self._send(refused.status, _json({"error": refused.message}))
            return
        except Exception as err:  # a bug must not kill the server or lose the file
            message = f"{type(err).__name__}: {err}"
            self._send(HTTPStatus.INTERNAL_SERVER_ERROR, _json({"error": message}))
            return
        self._send(HTTPStatus.OK, answer, seconds=time.perf_counter() - start)

    def _route(self, method: str) -> _Answer:
        app = self.app
        host = self.headers.get("Host")
        if host not in app.allowed_hosts():
            raise _Refused(HTTPStatus.FORBIDDEN, f"unexpected Host {host!r}")
        parts = urlsplit(self.path)
        query = parse_qs(parts.query)
        token = self.headers.get(TOKEN_HEADER)
        if token is None and method == "GET" and query.get("token"):
            token = query["token"][0]
        if not app.token_ok(token):
            raise _Refused(HTTPStatus.FORBIDDEN, "missing or wrong token")
        route = parts.path
        if route in _STATIC:
            self._only(method, "GET")
            return app.static(route)
        if route == "/api/state":
            self._only(method, "GET")
            return app.state()
        match = _FRAME_ROUTE.match(route)
        if match is None:
            raise _Refused(HTTPStatus.NOT_FOUND, "no such route")
        i = app.index_of(match.group(1))
        sub = match.group(2)
        handlers_get: dict[str | None, Callable[[int], _Answer]] = {
            None: app.frame,
            "image": app.image,
            "superpixels": app.superpixels_answer,
        }
        handlers_post: dict[str | None, Callable[[int, dict[str, Any]], _Answer]] = {
            None: app.save,
            "grabcut": app.grabcut,
            "boxes": app.boxes,
        }
        if method == "GET" and sub in handlers_get:
            return handlers_get[sub](i)
        if method == "POST" and sub in handlers_post:
            self._same_origin()
            return handlers_post[sub](i, self._body())
        allowed = "GET" if sub in handlers_get else "POST"
        raise _Refused(HTTPStatus.METHOD_NOT_ALLOWED, f"{method} not allowed here ({allowed})")

    def _only(self, method: str, allowed: str) -> None:
        if method != allowed:
            raise _Refused(HTTPStatus.METHOD_NOT_ALLOWED, f"{method} not allowed here")

    def _same_origin(self) -> None:
        origin = self.headers.get("Origin")
        allowed = {f"http://{h}" for h in self.app.allowed_hosts()}
        if origin is not None and origin not in allowed:
            raise _Refused(HTTPStatus.FORBIDDEN, f"cross-origin write from {origin!r} refused")
        site = self.headers.get("Sec-Fetch-Site")
        if site is not None and site not in ("same-origin", "none"):
            raise _Refused(HTTPStatus.FORBIDDEN, f"cross-site write ({site}) refused")
        if self.headers.get(TOKEN_HEADER) is None:
            raise _Refused(HTTPStatus.FORBIDDEN, f"writes need the {TOKEN_HEADER} header")
        if (self.headers.get("Content-Type") or "").split(";")[0].strip() != "application/json":
            raise _Refused(HTTPStatus.UNSUPPORTED_MEDIA_TYPE, "expected application/json")

    def _body(self) -> dict[str, Any]:
        if "chunked" in (self.headers.get("Transfer-Encoding") or "").lower():
            raise _Refused(HTTPStatus.LENGTH_REQUIRED, "chunked bodies are not accepted")
        length_text = self.headers.get("Content-Length")
        if length_text is None or not length_text.isdigit():
            raise _Refused(HTTPStatus.LENGTH_REQUIRED, "expected a Content-Length")
        length = int(length_text)
        if length > self.app.max_body:
            self.close_connection = True  # the body is not read: do not reuse the stream
            raise _Refused(
                HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                f"body of {length} bytes, at most {self.app.max_body}",
            )
        raw = self.rfile.read(length)
        try:
            body = json.loads(raw)
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise _Refused(HTTPStatus.BAD_REQUEST, f"not JSON ({err})") from err
        if not isinstance(body, dict):
            raise _Refused(HTTPStatus.BAD_REQUEST, "expected a JSON object")
        return body

    def _send(self, status: HTTPStatus, answer: _Answer, *, seconds: float = 0.0) -> None:
        self.send_response(status)
        self.send_header("Content-Type", answer.content_type)
        self.send_header("Content-Length", str(len(answer.body)))
        self.send_header("Content-Security-Policy", CSP)
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("Cache-Control", "no-store")
        self.send_header("Cross-Origin-Resource-Policy", "same-origin")
        self.send_header("X-Frame-Options", "DENY")
        if seconds:
            self.send_header("Server-Timing", f"app;dur={seconds * 1000:.1f}")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(answer.body)


__all__ = ["CSP", "HOST", "TOKEN_HEADER", "AnnotationServer"]
