"""``rliac-data annotate`` and ``rliac-data annotations ...``: one-line output, clean errors."""

from __future__ import annotations

import json
import re
import signal
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rliac_data import open_dataset
from rliac_data.annotations.file import AnnotationFile
from rliac_data.cli import main

CLI = [sys.executable, "-c", "from rliac_data.cli import main; main()"]


def _run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.output


def test_annotate_selects_bootstraps_resumes(room: Path, bare_room: Path, tmp_path: Path) -> None:
    out = tmp_path / "ANN.json"
    code, text = _run(
        "annotate",
        str(room),
        "--out",
        str(out),
        "--select",
        "6",
        "--seed",
        "1",
        "--min-gap-s",
        "0.5",
        "--no-serve",
        "-q",
    )
    assert code == 0, text
    assert "selected 6 of 30 frames, stratified by area" in text and "6 frames bootstrapped" in text
    ann = AnnotationFile.load(out)
    assert ann.counts()["bootstrapped"] == 6 and ann.selection["seed"] == 1
    with_split = AnnotationFile.load(out).eval_split
    assert len(with_split) == 6
    code, text = _run(
        "annotate", str(room), "--out", str(out), "--select", "20", "--no-serve", "-q"
    )
    assert code == 0 and "resuming" in text and "0 frames bootstrapped" in text
    assert len(AnnotationFile.load(out)) == 6  # the file's selection is kept
    code, text = _run("annotate", str(bare_room), "--out", str(out), "--no-serve", "-q")
    assert code == 1 and text.startswith("error:") and "another version" in text
    assert len(text.strip().splitlines()) == 1
    code, text = _run("annotations", "status", str(out))
    assert code == 0 and "0 of 6 frames done" in text
    code, text = _run("annotations", "status", str(out), "--json")
    assert json.loads(text)["counts"]["bootstrapped"] == 6


def test_export_import_agree_commit_through_the_cli(bare_room: Path, tmp_path: Path) -> None:
    ann = tmp_path / "A.json"
    assert (
        _run("annotate", str(bare_room), "--out", str(ann), "--select", "4", "--no-serve", "-q")[0]
        == 0
    )
    code, text = _run(
        "annotations", "export", str(ann), "--format", "cvat", str(tmp_path / "a.xml")
    )
    assert code == 0 and "4 frames in cvat" in text
    code, text = _run(
        "annotations",
        "import",
        str(tmp_path / "a.xml"),
        "--dataset",
        str(bare_room),
        "--into",
        str(tmp_path / "B.json"),
    )
    assert code == 0 and "4 frames added" in text
    code, text = _run("annotations", "agree", str(ann), str(tmp_path / "B.json"))
    assert code == 0 and re.search(r"overall\s+1\.000\s+1\.000\s+1\.000", text)
    code, text = _run(
        "annotations",
        "commit",
        str(tmp_path / "B.json"),
        "--dataset",
        str(bare_room),
        "-o",
        str(tmp_path / "gt.mcap"),
    )
    assert code == 0 and "4 frames of ground truth" in text
    code, text = _run(
        "annotations", "export", str(ann), "--format", "cvat", str(tmp_path / "a.xml")
    )
    assert code == 1 and "--force" in text
    code, text = _run(
        "annotations",
        "import",
        str(tmp_path / "nothing.json"),
        "--dataset",
        str(bare_room),
        "--into",
        str(tmp_path / "B.json"),
    )
    assert code == 1 and "no such file" in text
    (tmp_path / "cut.json").write_text(AnnotationFile.load(ann).path.read_text()[:-9])
    code, text = _run("annotations", "agree", str(ann), str(tmp_path / "cut.json"))
    assert code == 1 and "truncated" in text and len(text.strip().splitlines()) == 1


def test_bootstrap_against_the_datasets_truth(room: Path, tmp_path: Path) -> None:
    boot, truth = tmp_path / "boot.json", tmp_path / "truth.json"
    assert (
        _run("annotate", str(room), "--out", str(boot), "--select", "5", "--no-serve", "-q")[0] == 0
    )
    code, text = _run("annotations", "truth", str(room), "--out", str(truth), "--like", str(boot))
    assert code == 0 and "the ground truth of 5 frames" in text
    got = AnnotationFile.load(truth)
    assert set(got.frames) == set(AnnotationFile.load(boot).frames)
    with open_dataset(room) as ds:
        got.check_dataset(ds)  # bound to this version of the room
        for name, frame in got.frames.items():
            exact = ds.read(name, fields=("gt_saliency", "gt_boxes"))
            assert np.array_equal(frame.mask(), exact.gt_saliency) and frame.boxes == exact.gt_boxes
    code, text = _run("annotations", "agree", str(boot), str(truth), "--json")
    overall = json.loads(text)["overall"]
    assert code == 0 and 0.7 < overall["iou"] < 1.0 and overall["kappa"] > 0.7
    code, text = _run("annotations", "truth", str(room), "--out", str(truth))
    assert code == 1 and "--force" in text


def _start(*args: str) -> tuple[subprocess.Popen[str], str]:
    proc = subprocess.Popen(
        [*CLI, *args], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        # a shell's background job (`make test &`) ignores SIGINT, and a child keeps that:
        # the Ctrl-C this test sends would never arrive
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    assert proc.stdout is not None
    for line in proc.stdout:
        if line.startswith("annotator: "):
            return proc, line.split(" ", 1)[1].strip()
        if line.startswith("error:"):
            proc.wait(10)
            return proc, line
    proc.wait(10)
    return proc, ""


@pytest.mark.slow
def test_the_served_annotator_prints_its_url_refuses_a_second_and_stops(
    bare_room: Path, tmp_path: Path
) -> None:
    ann = tmp_path / "A.json"
    proc, url = _start(
        "annotate",
        str(bare_room),
        "--out",
        str(ann),
        "--select",
        "2",
        "--bootstrap",
        "none",
        "--no-browser",
        "-q",
    )
    try:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/\?token=[\w-]{40,}", url), url
        port = int(url.split(":")[2].split("/")[0])
        with urllib.request.urlopen(url, timeout=10) as page:
            assert b"annotator.js" in page.read()
        second = subprocess.run(
            [*CLI, "annotate", str(bare_room), "--out", str(ann), "--no-browser"],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert second.returncode == 1 and "already open in another annotator" in second.stderr
        other = tmp_path / "B.json"
        busy = subprocess.run(
            [
                *CLI,
                "annotate",
                str(bare_room),
                "--out",
                str(other),
                "--select",
                "1",
                "--bootstrap",
                "none",
                "--port",
                str(port),
                "--no-browser",
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert busy.returncode == 1 and f"port {port} is in use" in busy.stderr
        assert "Traceback" not in busy.stderr + second.stderr
    finally:
        proc.send_signal(signal.SIGINT)
        rest = _stopped(proc)
    assert proc.returncode == 0 and "stopped;" in rest
    assert AnnotationFile.load(ann).counts()["todo"] == 2


def _stopped(proc: subprocess.Popen[str]) -> str:
    """What ``proc`` printed once it stopped (fails after 30 s)."""
    try:
        return proc.communicate(timeout=30)[0]
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail(f"the annotator did not stop within 30 s: {proc.communicate()[0]!r}")


@pytest.mark.slow
def test_kill_stops_the_annotator_as_ctrl_c_does(bare_room: Path, tmp_path: Path) -> None:
    ann = tmp_path / "A.json"
    args = ("annotate", str(bare_room), "--out", str(ann), "--select", "1", "--bootstrap",
            "none", "--no-browser", "-q")  # fmt: skip
    proc, url = _start(*args)
    assert url.startswith("http://127.0.0.1:"), url
    proc.terminate()  # SIGTERM
    assert "stopped;" in _stopped(proc) and proc.returncode == 0
    again, url = _start(*args)  # the file's lock was released: it opens again
    try:
        assert url.startswith("http://127.0.0.1:"), url
    finally:
        again.send_signal(signal.SIGINT)
        _stopped(again)
