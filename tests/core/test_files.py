"""Atomic writes and PNG files (rliac_data.files), read back by independent readers."""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest
from PIL import Image

from rliac_data.errors import DatasetError
from rliac_data.files import (
    atomic_path,
    atomic_write_bytes,
    atomic_write_text,
    code_hash,
    file_hash,
    read_png,
    remove_stale,
    stale_paths,
    temp_path,
    write_png,
)


class Boom(Exception):
    pass


def test_text_and_bytes_are_written_and_no_temporary_file_is_left(tmp_path: Path) -> None:
    atomic_write_text(tmp_path / "a.json", '{"é": 1}\n')
    atomic_write_bytes(tmp_path / "b.bin", b"\x00\xff", fsync=True)
    atomic_write_text(tmp_path / "a.json", "second\n")  # replaces
    assert (tmp_path / "a.json").read_bytes() == b"second\n"
    assert (tmp_path / "b.bin").read_bytes() == b"\x00\xff"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.bin"]


def test_a_failing_writer_leaves_the_original_and_no_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "results.json"
    target.write_text("old")
    seen = []
    with pytest.raises(Boom), atomic_path(target) as tmp:
        seen.append(tmp)
        tmp.write_text("half")
        raise Boom
    assert target.read_text() == "old"
    assert seen[0].parent == tmp_path and not seen[0].exists()
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]
    with pytest.raises(KeyboardInterrupt), atomic_path(tmp_path / "new.npz", suffix=".npz") as tmp:
        np.savez(tmp, x=np.arange(3))
        raise KeyboardInterrupt
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_a_writer_that_needs_a_path_gets_the_suffix_it_keeps(tmp_path: Path) -> None:
    target = tmp_path / "cache.npz"
    with atomic_path(target, suffix=".npz") as tmp:
        assert tmp.name.endswith(".part.npz")
        np.savez(tmp, x=np.arange(5))  # np.savez would append .npz to any other name
    with np.load(target) as data:
        np.testing.assert_array_equal(data["x"], np.arange(5))
    assert [p.name for p in tmp_path.iterdir()] == ["cache.npz"]


def test_temporary_names_are_beside_the_target_and_unique_per_process(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    names = {temp_path(target) for _ in range(50)}
    assert len(names) == 50
    for name in names:
        assert name.parent == tmp_path and re.fullmatch(
            rf"\.out\.json\.[0-9a-f]{{6}}-{os.getpid()}\.[0-9a-f]{{8}}\.part", name.name
        )


def test_a_folder_replaces_a_folder_whole_or_not_at_all(tmp_path: Path) -> None:
    out = tmp_path / "frames"
    out.mkdir()
    (out / "old.txt").write_text("old")
    with pytest.raises(Boom), atomic_path(out) as tmp:
        tmp.mkdir()
        (tmp / "new.txt").write_text("new")
        raise Boom
    assert [p.name for p in out.iterdir()] == ["old.txt"]
    with atomic_path(out) as tmp:
        tmp.mkdir()
        (tmp / "new.txt").write_text("new")
    assert [p.name for p in out.iterdir()] == ["new.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["frames"]  # the old one moved aside is gone
    with atomic_path(out) as tmp:  # a file onto a folder (an export in another format)
        tmp.write_text("file")
    assert out.read_text() == "file"


def test_16_bit_png_round_trip_matches_opencv_and_pillow(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    depth = rng.integers(0, 65536, size=(7, 11), dtype=np.uint16)
    depth[0, 0], depth[0, 1] = 0, 65535
    path = tmp_path / "sub" / "depth.png"
    write_png(path, depth)  # creates the folder
    np.testing.assert_array_equal(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), depth)
    with Image.open(path) as im:
        assert im.size == (11, 7)
        np.testing.assert_array_equal(np.asarray(im).astype(np.uint16), depth)
    back = read_png(path, kind="depth")
    assert back.dtype == np.uint16
    np.testing.assert_array_equal(back, depth)
    assert [p.name for p in path.parent.iterdir()] == ["depth.png"]


def test_8_bit_rgb_and_mask_round_trip_matches_pillow(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    rgb = rng.integers(0, 256, size=(5, 6, 3), dtype=np.uint8)
    write_png(tmp_path / "rgb.png", rgb)
    with Image.open(tmp_path / "rgb.png") as im:
        assert im.mode == "RGB"  # stored as RGB, not the BGR OpenCV holds
        np.testing.assert_array_equal(np.asarray(im), rgb)
    np.testing.assert_array_equal(read_png(tmp_path / "rgb.png", kind="rgb"), rgb)
    mask = np.array([[0, 128, 255]], dtype=np.uint8)
    write_png(tmp_path / "mask.png", mask)
    with Image.open(tmp_path / "mask.png") as im:
        assert im.mode == "L"
        np.testing.assert_array_equal(np.asarray(im), mask)
    for kind in ("mask", "mono8", "depth"):
        got = read_png(tmp_path / "mask.png", kind=kind)
        assert got.dtype == np.uint8
        np.testing.assert_array_equal(got, mask)


def test_png_errors_name_the_file_and_what_was_expected(tmp_path: Path) -> None:
    with pytest.raises(DatasetError, match="float32"):
        write_png(tmp_path / "x.png", np.zeros((2, 2), np.float32))
    assert not (tmp_path / "x.png").exists()
    with pytest.raises(DatasetError, match=r"nope\.png: no such file"):
        read_png(tmp_path / "nope.png", kind="rgb")
    (tmp_path / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n truncated")
    with pytest.raises(DatasetError, match=r"bad\.png: cannot decode"):
        read_png(tmp_path / "bad.png", kind="depth")
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(tmp_path / "colour.png")
    with pytest.raises(DatasetError, match="one-channel 8-bit mask"):
        read_png(tmp_path / "colour.png", kind="mono8")
    with pytest.raises(DatasetError, match="one-channel depth"):
        read_png(tmp_path / "colour.png", kind="depth")
    assert read_png(tmp_path / "colour.png", kind="mask").shape == (2, 2)  # first channel
    write_png(tmp_path / "deep.png", np.zeros((2, 2), np.uint16))
    with pytest.raises(DatasetError, match="8-bit"):
        read_png(tmp_path / "deep.png", kind="mono8")
    with pytest.raises(DatasetError, match="8-bit mask"):
        read_png(tmp_path / "deep.png", kind="mask")


def dead_pid() -> int:
    """The pid of a process that ran and is gone (reaped)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_stale_temporary_paths_are_those_of_dead_processes_of_this_machine(
    tmp_path: Path,
) -> None:
    target = tmp_path / "out.mcap"
    mine = temp_path(target)
    host, pid = mine.name.split(".")[3].split("-")
    assert int(pid) == os.getpid()
    dead = dead_pid()
    names = {
        "dead": f".out.mcap.{host}-{dead}.0123abcd.part",
        "dead_folder": f".out.mcap.{host}-{dead}.4567abcd.part",
        "legacy": f".out.mcap.{dead}.89abcdef.part.npz",  # before the host was in the name
        "live": f".out.mcap.{host}-{os.getppid()}.0123abcd.part",
        "mine": mine.name,
        "other_host": f".out.mcap.{'0' if host[0] != '0' else '1'}{host[1:]}-{dead}.0123abcd.part",
        "old": f".out.mcap.{host}-{dead}.0123abcd.part.old",
        "other_target": f".out.mcap.layer.mcap.{host}-{dead}.0123abcd.part",
        "not_temporary": f".out.mcap.{dead}.notes",
    }
    for key, name in names.items():
        if key == "dead_folder":
            (tmp_path / name).mkdir()
            (tmp_path / name / "x.db3").write_bytes(bytes(2048))
        else:
            (tmp_path / name).write_bytes(bytes(1024))
    # a .part.old with the target absent is the only copy of the old content
    expected = sorted(tmp_path / names[k] for k in ("dead", "dead_folder", "legacy"))
    assert stale_paths(target) == expected
    target.write_bytes(b"new")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        removed = remove_stale(target)
    assert removed == sorted([*expected, tmp_path / names["old"]])
    assert [str(w.message) for w in caught] == [
        f"{target}: removed 4 stale temporary files (5 KiB) of processes that no longer run: "
        + ", ".join(p.name for p in removed)
    ]
    left = {p.name for p in tmp_path.iterdir()}
    assert left == {"out.mcap"} | {
        names[k] for k in ("live", "mine", "other_host", "other_target", "not_temporary")
    }
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert remove_stale(target) == []  # nothing left to say
        assert remove_stale(tmp_path / "missing" / "x.mcap") == []


def test_a_writer_that_cleans_removes_the_stale_parts_before_its_own(tmp_path: Path) -> None:
    target = tmp_path / "a.json"
    host = temp_path(target).name.split(".")[3].split("-")[0]
    stale = tmp_path / f".a.json.{host}-{dead_pid()}.0123abcd.part"
    stale.write_text("half")
    with atomic_path(target) as tmp:  # not asked to clean: a write among many
        tmp.write_text("1")
    assert stale.exists()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with atomic_path(target, clean=True) as tmp:
            tmp.write_text("2")
    assert len(caught) == 1 and stale.name in str(caught[0].message)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]


def test_file_hash_is_sha256_of_the_bytes(tmp_path: Path) -> None:
    data = bytes(range(256)) * 5000  # over one 1 MiB block
    (tmp_path / "w.bin").write_bytes(data)
    assert file_hash(tmp_path / "w.bin") == hashlib.sha256(data).hexdigest()
    with pytest.raises(DatasetError, match="cannot read"):
        file_hash(tmp_path / "none.bin")


def test_code_hash_of_a_package_covers_every_module_below_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    pkg = tmp_path / "hashed_pkg"
    (pkg / "inner").mkdir(parents=True)
    sources = {
        pkg / "__init__.py": b"A = 1\n",
        pkg / "zeta.py": b"Z = 1\n",
        pkg / "alpha.py": b"raise RuntimeError('hashing must not run a module')\n",
        pkg / "inner" / "__init__.py": b"",
        pkg / "inner" / "deep.py": b"D = 1\n",
    }
    for path, text in sources.items():
        path.write_bytes(text)
    monkeypatch.syspath_prepend(str(tmp_path))
    # the package's __init__, then every module below it by name
    order = ["__init__.py", "alpha.py", "inner/__init__.py", "inner/deep.py", "zeta.py"]
    expected = hashlib.sha256(b"".join((pkg / p).read_bytes() for p in order)).hexdigest()
    assert code_hash("hashed_pkg") == expected
    assert code_hash("hashed_pkg.zeta") == hashlib.sha256(b"Z = 1\n").hexdigest()
    (pkg / "inner" / "deep.py").write_bytes(b"D = 2\n")  # an edit deep down is a new hash
    code_hash.cache_clear()  # (one hash a process: its source is read once)
    assert code_hash("hashed_pkg") != expected
    with pytest.raises(ModuleNotFoundError):
        code_hash("hashed_pkg.missing")
