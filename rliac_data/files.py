"""Files on disk, written once: atomic replacement and lossless PNG images.

A write goes to a temporary path beside the target (same folder, so the
rename is atomic; named ``.<target name>.<host>-<pid>.<random>.part``, so
parallel workers writing the same target never share one) and is renamed
onto the target only when it succeeded; on an error (Ctrl-C included) the
temporary path is removed and the target keeps its old content, or stays
absent.

A process killed outright (SIGKILL, a power cut) cannot remove its
temporary path. The writers of datasets, conversions and exports start with
:func:`remove_stale` (``temp_path(..., clean=True)``): the temporary paths of
the same target whose name says they belong to a process of this machine
that no longer runs are removed, with one warning line. Those of live
processes, of other machines (a shared folder) and a ``.part.old`` holding
the only copy of a target that a killed rename left absent are kept.

- :func:`atomic_path`: a context manager yielding that temporary path, for
  writers that want a path (``np.savez``, a rosbag writer, a folder of files).
- :func:`atomic_write_bytes`, :func:`atomic_write_text`: the one-call forms.
- :func:`temp_path`, :func:`replace_path`, :func:`remove_path`: the three
  steps, for a streaming writer whose open and close are separate calls.
- :func:`write_png`, :func:`read_png`: 8-bit RGB and 8/16-bit one-channel
  PNGs, errors naming the file.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.machinery
import importlib.util
import os
import pkgutil
import re
import secrets
import shutil
import socket
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from rliac_data.errors import DatasetError, RliacWarning

#: The ``kind`` values of :func:`read_png`.
PNG_KINDS = ("rgb", "depth", "mask", "mono8")


#: This machine, as temporary names carry it: a pid means something only on its host.
_HOST = hashlib.sha256(socket.gethostname().encode()).hexdigest()[:6]


def temp_path(path: str | os.PathLike[str], *, suffix: str = "", clean: bool = False) -> Path:
    """A fresh temporary path beside ``path``, not created.

    Args:
        path: the target.
        suffix: appended after ``.part``, for writers that pick the format
            from the name (``.npz`` for ``np.savez``, which adds it otherwise).
        clean: first :func:`remove_stale` the temporary paths of ``path`` left by
            dead processes (a writer that starts; not per-file writes in a loop,
            which would list the folder each time).
    """
    target = Path(path)
    if clean:
        remove_stale(target)
    token = secrets.token_hex(4)  # threads of one process share the pid
    return target.with_name(f".{target.name}.{_HOST}-{os.getpid()}.{token}.part{suffix}")


def _pid_runs(pid: int) -> bool:
    """Whether process ``pid`` runs on this machine (a zombie, or another user's, counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except OSError:  # e.g. pid out of range
        return False
    return True


def stale_paths(path: str | os.PathLike[str]) -> list[Path]:
    """The temporary paths of target ``path`` left by processes that no longer run.

    A name ``.<target name>.<host>-<pid>.<random>.part[<suffix>]`` (or, as
    older versions wrote it, ``.<target name>.<pid>.<random>.part...``) is
    stale when its host is this machine and process ``pid`` does not run. A
    ``.part.old`` is kept while the target is absent: a rename killed
    half-way left the old content there only.
    """
    target = Path(path)
    prefix = f".{target.name}."
    try:
        entries = list(os.scandir(target.parent))
    except OSError:
        return []
    stale = []
    for entry in entries:
        if not entry.name.startswith(prefix):
            continue
        found = _TEMP_NAME.fullmatch(entry.name[len(prefix) :])
        if found is None:
            continue
        host, pid = found["host"], int(found["pid"])
        if (host is not None and host != _HOST) or pid == os.getpid() or _pid_runs(pid):
            continue
        if found["suffix"] == ".old" and not target.exists():
            continue
        stale.append(target.parent / entry.name)
    return sorted(stale)


_TEMP_NAME = re.compile(r"(?:(?P<host>[0-9a-f]{6})-)?(?P<pid>\d+)\.[0-9a-f]{8}\.part(?P<suffix>.*)")


def _size(path: Path) -> int:
    if path.is_dir() and not path.is_symlink():
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    return path.lstat().st_size


def _megabytes(size: int) -> str:
    return f"{size / 2**20:.1f} MiB" if size >= 2**20 else f"{size / 2**10:.0f} KiB"


def remove_stale(path: str | os.PathLike[str]) -> list[Path]:
    """Remove :func:`stale_paths` of ``path``, saying so in one warning line; what was removed."""
    removed, size = [], 0
    for stale in stale_paths(path):
        try:
            size += _size(stale)
            remove_path(stale)
        except OSError:
            continue  # another process removed it first
        if not stale.exists():
            removed.append(stale)
    if removed:
        what = "file" if len(removed) == 1 else "files"
        warnings.warn(
            f"{path}: removed {len(removed)} stale temporary {what} ({_megabytes(size)}) "
            f"of processes that no longer run: {', '.join(p.name for p in removed)}",
            RliacWarning,
            stacklevel=3,
        )
    return removed


def remove_path(path: Path) -> None:
    """Remove a file or a folder tree, if there is one."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        path.unlink(missing_ok=True)


def replace_path(tmp: Path, path: str | os.PathLike[str]) -> None:
    """Move ``tmp`` (a file or a folder) onto ``path``, replacing what is there.

    A file onto a file is one atomic rename. A folder, or anything onto a
    folder, takes two renames: the old content moves aside first and is
    removed last, so ``path`` is never half old and half new.
    """
    target = Path(path)
    if not (tmp.is_dir() or target.is_dir()) or not target.exists():
        os.replace(tmp, target)
        return
    old = temp_path(target, suffix=".old")
    target.rename(old)
    try:
        tmp.rename(target)
    except BaseException:
        old.rename(target)
        raise
    remove_path(old)


@contextmanager
def atomic_path(
    path: str | os.PathLike[str], *, suffix: str = "", clean: bool = False
) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` that replaces ``path`` on success.

    The caller creates a file or a folder there. On an exception the
    temporary path is removed and ``path`` is left as it was; a body that
    creates nothing leaves ``path`` alone too.

    Args:
        path: the target; its folder must exist.
        suffix, clean: as :func:`temp_path`'s.
    """
    tmp = temp_path(path, suffix=suffix, clean=clean)
    try:
        yield tmp
        if tmp.exists():
            replace_path(tmp, path)
    finally:
        remove_path(tmp)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *, fsync: bool = False) -> None:
    """Write ``data`` to ``path`` atomically.

    Args:
        fsync: flush the file to the disk before the rename (a file of hand
            work that a power cut must not lose).
    """
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)
        if fsync:
            f.flush()
            os.fsync(f.fileno())


def atomic_write_text(
    path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8", fsync: bool = False
) -> None:
    """Write ``text`` to ``path`` atomically (``encoding``, newlines as given)."""
    atomic_write_bytes(path, text.encode(encoding), fsync=fsync)


def write_png(path: str | os.PathLike[str], image: np.ndarray) -> None:
    """Write a lossless PNG atomically: HxWx3 uint8 RGB, or HxW uint8 / uint16 (e.g. depth in mm).

    The missing parent folders are created.

    Raises:
        DatasetError: another shape or type, or the file cannot be written.
    """
    import cv2

    if image.ndim == 3:
        if image.shape[2] != 3 or image.dtype != np.uint8:
            msg = f"{path}: expected an HxWx3 uint8 RGB image, but got {image.dtype} {image.shape}"
            raise DatasetError(msg)
        data = np.ascontiguousarray(image[:, :, ::-1])  # cv2 writes BGR
    elif image.ndim == 2 and image.dtype in (np.uint8, np.uint16):
        data = np.ascontiguousarray(image)
    else:
        msg = f"{path}: expected an HxW uint8/uint16 image, but got {image.dtype} {image.shape}"
        raise DatasetError(msg)
    ok, buf = cv2.imencode(".png", data, [cv2.IMWRITE_PNG_COMPRESSION, 1])
    try:
        if not ok:
            raise OSError("the encoder failed")
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, buf.tobytes())
    except OSError as err:
        msg = f"{path}: cannot write the PNG ({err.strerror or err})"
        raise DatasetError(msg) from err


def read_png(path: str | os.PathLike[str], *, kind: str) -> np.ndarray:
    """Read an image file as it is stored.

    Args:
        path: the image file.
        kind: ``rgb`` (-> HxWx3 uint8 RGB), ``depth`` (-> HxW uint8 or uint16, as
            stored), ``mask`` (-> HxW uint8; a colour mask is reduced to its
            first channel) or ``mono8`` (-> HxW uint8; any other image refused).

    Raises:
        DatasetError: the file is missing, unreadable, truncated or of another kind.
    """
    import cv2

    if kind not in PNG_KINDS:
        msg = f"Expected kind to be one of {PNG_KINDS}, but got {kind!r}"
        raise ValueError(msg)
    path = Path(path)
    if not path.is_file():
        msg = f"{path}: no such file"
        raise DatasetError(msg)
    flags = cv2.IMREAD_COLOR if kind == "rgb" else cv2.IMREAD_UNCHANGED
    image = cv2.imread(str(path), flags)
    if image is None:
        msg = f"{path}: cannot decode the image (unreadable or truncated)"
        raise DatasetError(msg)
    if kind == "rgb":
        return np.ascontiguousarray(image[:, :, ::-1])
    if kind == "mono8" and (image.ndim != 2 or image.dtype != np.uint8):
        msg = f"{path}: expected a one-channel 8-bit mask, but got {image.dtype} {image.shape}"
        raise DatasetError(msg)
    if image.ndim == 3:
        if kind == "depth":
            msg = f"{path}: expected a one-channel depth image, but got {image.shape[2]} channels"
            raise DatasetError(msg)
        image = image[:, :, 0]
    if kind == "mask" and image.dtype != np.uint8:
        msg = f"{path}: expected an 8-bit mask, but got {image.dtype}"
        raise DatasetError(msg)
    if kind == "depth" and image.dtype not in (np.uint8, np.uint16):
        msg = f"{path}: expected 8- or 16-bit depth, but got {image.dtype}"
        raise DatasetError(msg)
    return np.ascontiguousarray(image)


def file_hash(path: str | os.PathLike[str]) -> str:
    """sha256 (hex) of a file's bytes, read in 1 MiB blocks (a model or weights file's identity).

    Raises:
        DatasetError: the file cannot be read.
    """
    try:
        with Path(path).open("rb") as fh:
            return hashlib.file_digest(fh, "sha256").hexdigest()
    except OSError as err:
        msg = f"{path}: cannot read the file to hash it ({err.strerror or err})"
        raise DatasetError(msg) from err


@functools.lru_cache(maxsize=8)
def code_hash(*modules: str) -> str:
    """sha256 (hex) of the source files of ``modules``: an edited algorithm gets new cache keys.

    A package stands for its ``__init__`` and then every module below it,
    sorted by name. Modules are read, not run (``pkgutil.walk_packages``
    imports the sub-packages it looks inside).
    """
    digest = hashlib.sha256()
    for name in modules:
        names = [name]
        below = _spec(name).submodule_search_locations
        if below is not None:
            names += sorted(m.name for m in pkgutil.walk_packages(list(below), f"{name}."))
        for each in names:
            digest.update(Path(str(_spec(each).origin)).read_bytes())
    return digest.hexdigest()


def _spec(name: str) -> importlib.machinery.ModuleSpec:
    """Where module ``name`` lives, found without running it."""
    spec = importlib.util.find_spec(name)
    if spec is None or spec.origin is None:
        raise ModuleNotFoundError(f"no source for module {name}")
    return spec


__all__ = [
    "PNG_KINDS",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "code_hash",
    "file_hash",
    "read_png",
    "remove_path",
    "remove_stale",
    "replace_path",
    "stale_paths",
    "temp_path",
    "write_png",
]
