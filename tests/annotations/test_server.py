"""The annotator's server: its security rules and its API, over real HTTP on 127.0.0.1."""

from __future__ import annotations

import http.client
import json
import socket
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rliac_data import open_dataset
from rliac_data.annotations import rle
from rliac_data.annotations.file import AnnotationFile, editing
from rliac_data.annotations.server import CSP, AnnotationServer
from rliac_data.errors import AnnotationError, DatasetError


@pytest.fixture
def served(bare_room: Path, tmp_path: Path) -> Iterator[AnnotationServer]:
    ds = open_dataset(bare_room)
    ann = AnnotationFile.new(ds, ds.names[:4])
    ann.save(tmp_path / "ANN.json")
    with AnnotationServer(ann, ds, mode="seg+grabcut", who="ana") as server:
        server.start()
        yield server
    ds.close()


def _ask(
    server: AnnotationServer,
    method: str,
    path: str,
    body: Any = None,
    *,
    token: bool = True,
    headers: dict[str, str] | None = None,
) -> tuple[int, bytes, http.client.HTTPResponse]:
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    sent = {"Host": f"127.0.0.1:{server.port}"}
    if token:
        sent["X-Rliac-Token"] = server.token
    data = None
    if body is not None:
        data = body if isinstance(body, bytes) else json.dumps(body).encode()
        sent["Content-Type"] = "application/json"
    sent.update(headers or {})
    conn.request(method, path, body=data, headers=sent)
    answer = conn.getresponse()
    payload = answer.read()
    conn.close()
    return answer.status, payload, answer


def _mask_body(mask: np.ndarray) -> dict[str, Any]:
    return {"size": list(mask.shape), "counts": rle.runs(mask)}


def test_token_host_routes_and_headers(served: AnnotationServer) -> None:
    status, body, answer = _ask(served, "GET", "/api/state")
    assert status == 200 and json.loads(body)["frames"][0]["status"] == "todo"
    assert answer.getheader("Content-Security-Policy") == CSP
    assert "script-src 'self'" in CSP and "unsafe-inline" not in CSP
    assert answer.getheader("Referrer-Policy") == "no-referrer"
    assert _ask(served, "GET", "/api/state", token=False)[0] == 403
    assert _ask(served, "GET", "/api/state", headers={"X-Rliac-Token": "x" * 43})[0] == 403
    page = _ask(served, "GET", f"/?token={served.token}", token=False)
    assert page[0] == 200 and f"annotator.js?token={served.token}".encode() in page[1]
    assert _ask(served, "GET", "/", token=False)[0] == 403
    # DNS rebinding: the right token under another host name is refused
    assert _ask(served, "GET", "/api/state", headers={"Host": "evil.example:80"})[0] == 403
    assert _ask(served, "GET", "/api/state", headers={"Host": f"localhost:{served.port}"})[0] == 200
    # a fixed route table: no path reaches a file
    for path in ("/../../etc/passwd", "/annotator.py", "/api/frames/..%2F..", "/api/frames/-1"):
        assert _ask(served, "GET", path)[0] == 404, path
    assert _ask(served, "GET", "/api/frames/4")[0] == 404  # the file has 4 frames
    assert _ask(served, "DELETE", "/api/frames/0")[0] == 405
    status, image, answer = _ask(served, "GET", "/api/frames/1/image")
    assert status == 200 and image[:8] == b"\x89PNG\r\n\x1a\n"
    status, raw, _ = _ask(served, "GET", "/api/frames/1/superpixels")
    assert status == 200 and len(raw) == 2 * 2 * 320 * 240


def test_writes_must_be_same_origin_bounded_and_json(served: AnnotationServer) -> None:
    mask = np.zeros((240, 320), bool)
    mask[100:120, 50:90] = True
    body = {"salient": _mask_body(mask), "ignore": None, "boxes": [], "status": "done"}
    evil = {"Origin": "http://evil.example"}
    assert _ask(served, "POST", "/api/frames/0", body, headers=evil)[0] == 403
    assert (
        _ask(served, "POST", "/api/frames/0", body, headers={"Sec-Fetch-Site": "cross-site"})[0]
        == 403
    )
    assert _ask(served, "POST", "/api/frames/0", body, token=False)[0] == 403
    wrong_type = {"Content-Type": "text/plain"}
    assert _ask(served, "POST", "/api/frames/0", body, headers=wrong_type)[0] == 415
    # a declared length over the bound is refused before any of the body is read
    conn = http.client.HTTPConnection("127.0.0.1", served.port, timeout=10)
    conn.putrequest("POST", "/api/frames/0", skip_host=True)
    for key, value in {
        "Host": f"127.0.0.1:{served.port}",
        "X-Rliac-Token": served.token,
        "Content-Type": "application/json",
        "Content-Length": str(served.max_body + 1),
    }.items():
        conn.putheader(key, value)
    conn.endheaders(b"{}")
    assert conn.getresponse().status == 413
    conn.close()
    no_length = {"Transfer-Encoding": "chunked"}
    assert _ask(served, "POST", "/api/frames/0", b"{}", headers=no_length)[0] == 411
    assert _ask(served, "POST", "/api/frames/0", b"{not json")[0] == 400
    small = {"salient": _mask_body(np.zeros((10, 10), bool))}
    status, answer, _ = _ask(served, "POST", "/api/frames/0", small)
    assert status == 400 and b"10x10, but the images are 320x240" in answer
    assert AnnotationFile.load(served.ann.path)[served.names[0]].status == "todo"  # nothing saved
    origin = {"Origin": served.origin, "Sec-Fetch-Site": "same-origin"}
    status, answer, _ = _ask(served, "POST", "/api/frames/0", body, headers=origin)
    assert status == 200 and json.loads(answer)["counts"]["done"] == 1
    saved = AnnotationFile.load(served.ann.path)[served.names[0]]
    assert saved.status == "done" and saved.boxes == () and saved.history[-1].who == "ana"
    assert np.array_equal(saved.mask() == 255, mask)


def test_grabcut_and_component_boxes(served: AnnotationServer) -> None:
    status, answer, _ = _ask(served, "POST", "/api/frames/2/grabcut", {"box": [100, 80, 220, 200]})
    assert status == 200
    fg = rle.decode(json.loads(answer)["salient"])
    assert fg.shape == (240, 320) and not fg[:80].any() and not fg[:, 220:].any()
    assert _ask(served, "POST", "/api/frames/2/grabcut", {"box": [5, 5, 1, 1]})[0] == 400
    mask = np.zeros((240, 320), bool)
    mask[10:30, 10:40] = True
    status, answer, _ = _ask(served, "POST", "/api/frames/2/boxes", {"salient": _mask_body(mask)})
    boxes = json.loads(answer)["boxes"]
    assert status == 200 and [(b["x_min"], b["y_min"], b["x_max"], b["y_max"]) for b in boxes] == [
        (10, 10, 40, 30)
    ]


def test_one_server_per_file_only_loopback_and_a_busy_port(bare_room: Path, tmp_path: Path) -> None:
    with open_dataset(bare_room) as ds:
        ann = AnnotationFile.new(ds, ds.names[:2])
        ann.save(tmp_path / "ANN.json")
        with pytest.raises(AnnotationError, match=r"binds 127\.0\.0\.1 only"):
            AnnotationServer(ann, ds, host="0.0.0.0")
        with AnnotationServer(ann, ds):
            with pytest.raises(DatasetError, match="already open in another annotator"):
                AnnotationServer(ann, ds).__enter__()
            with pytest.raises(DatasetError, match="already open"), editing(ann.path):
                pass
        with editing(ann.path):  # released on exit
            pass
        with socket.socket() as holder:
            holder.bind(("127.0.0.1", 0))
            holder.listen()
            busy = holder.getsockname()[1]
            with pytest.raises(AnnotationError, match=f"port {busy} is in use"):
                AnnotationServer(ann, ds, port=busy).__enter__()
        with editing(ann.path):  # a refused start leaves no lock behind
            pass
