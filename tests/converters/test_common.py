"""The pieces every converter shares: the conversion log and epilogue, the profile loader."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from rliac_data.converters import ConvertOptions
from rliac_data.converters._common import ConversionLog, load_profile, scale_depth_mm
from rliac_data.errors import ConversionError


class _Writer:
    """What ConversionLog.finish needs of a DatasetWriter."""

    def __init__(self) -> None:
        self.split: list[str] | None = None

    def set_eval_split(self, names: list[str]) -> None:
        self.split = list(names)


def test_the_epilogue_fails_with_the_reasons_when_nothing_was_written(tmp_path: Path) -> None:
    log = ConversionLog(tmp_path, "test", ConvertOptions())
    log.skip("a/a_0", "missing depth")
    log.skip("a/a_1", "missing depth")
    log.skip("a/a_2", "unreadable image", "a_2.png: truncated")
    with pytest.raises(
        ConversionError,
        match=r"no frame could be converted \(2 x missing depth; 1 x unreadable image\)",
    ):
        log.finish(_Writer())  # type: ignore[arg-type]


def test_the_epilogue_sets_the_eval_split_and_sums_up(tmp_path: Path) -> None:
    log = ConversionLog(tmp_path, "test", ConvertOptions(every=2))
    kept = [log.keep(t) for t in range(5)]
    assert kept == [True, False, True, False, True] and log.subsampled == 2
    for name in ("a/a_0", "a/a_2", "a/a_4"):
        log.wrote(name)
    writer = _Writer()
    summary = log.finish(writer, notes=["own note"], source_split=["a/a_2", "a/a_1"])  # type: ignore[arg-type]
    assert writer.split == ["a/a_2"]  # the source's split, cut to the written frames
    assert summary.notes == (
        "own note",
        "eval split: 1 frames",
        "eval split: 1 names match no written frame",
    )
    assert (summary.frames_written, summary.subsampled, summary.source) == (3, 2, tmp_path)
    # --eval-split wins over the source's, and naming only absent frames is an error
    given = ConversionLog(tmp_path, "test", ConvertOptions(eval_split=("a/a_9",)))
    given.wrote("a/a_0")
    with pytest.raises(ConversionError, match="none of them in the output: a/a_9"):
        given.finish(_Writer(), source_split=["a/a_0"])  # type: ignore[arg-type]


def test_strict_fails_on_the_first_skip_naming_source_and_frame(tmp_path: Path) -> None:
    log = ConversionLog(tmp_path / "src", "test", ConvertOptions(strict=True))
    with pytest.raises(ConversionError, match=r"src: frame x/x_3: unreadable rgb \(bad bytes\)"):
        log.skip("x/x_3", "unreadable rgb", "bad bytes")


def test_depth_counts_scale_to_rounded_clipped_millimetres() -> None:
    counts = np.array([[0, 1, 3, 60000]], dtype=np.uint16)
    np.testing.assert_array_equal(scale_depth_mm(counts, 0.5), [[0, 0, 2, 30000]])  # half to even
    np.testing.assert_array_equal(scale_depth_mm(counts, 2.0), [[0, 2, 6, 65535]])
    assert scale_depth_mm(counts, 1.0) is counts


@dataclass(frozen=True)
class _Profile:
    name: str
    rate_hz: float
    count: int
    on: bool
    topics: tuple[str, ...]


_KEYS = {
    "a": {"name": "name", "rate_hz": "rate_hz"},
    "b": {"count": "count", "on": "on", "topics": "topics"},
}


def test_one_loader_checks_every_key_and_type(tmp_path: Path) -> None:
    default = tmp_path / "default.toml"
    default.write_text('[a]\nname = "x"\nrate_hz = 5\n[b]\ncount = 2\non = true\ntopics = "/t"\n')
    base = load_profile(_Profile, _KEYS, default)
    assert base == _Profile("x", 5.0, 2, True, ("/t",))  # an integer is a number; a string a list
    own = tmp_path / "own.toml"
    own.write_text('[b]\ntopics = ["/u", "/v"]\n')
    assert load_profile(_Profile, _KEYS, default, own) == _Profile("x", 5.0, 2, True, ("/u", "/v"))
    for text, message in (
        ("[c]\nx = 1\n", r"unknown section \[c\]; expected one of a, b"),
        ("[a]\nrate = 1\n", r"unknown key 'rate' in \[a\]; expected name, rate_hz"),
        ("[a]\nrate_hz = true\n", r"expected \[a\] rate_hz to be a number, but got True"),
        ("[b]\ncount = 2.5\n", r"expected \[b\] count to be an integer"),
        ("[b]\ntopics = [1]\n", r"expected \[b\] topics to be a string or a list of strings"),
        ("[a\n", "Cannot read the profile"),
    ):
        own.write_text(text)
        with pytest.raises(ConversionError, match=message):
            load_profile(_Profile, _KEYS, default, own)
    with pytest.raises(ConversionError, match="Cannot read the profile"):
        load_profile(_Profile, _KEYS, default, tmp_path / "missing.toml")
    # the format's own default must set every key: a gap is a packaging error, said so
    default.write_text('[a]\nname = "x"\n')
    with pytest.raises(
        ConversionError, match="the default profile lacks count, on, rate_hz, topics"
    ):
        load_profile(_Profile, _KEYS, default)
