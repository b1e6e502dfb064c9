"""Plug-ins by entry point: a distribution of each kind shows in ``--help`` and runs, no CLI edited.

The example distribution (tests/plugins/example: a saliency method, a
proposal generator, a strategy, an annotation codec, a converter) is loaded
here through ``importlib.metadata.entry_points`` as its pyproject.toml
declares them, in this process; the same commands then run against it installed
for real with pip, beside the rliac wheel, in a fresh environment outside the
checkout (tests/fresh_env.py, the wheel test's kind of environment).
"""

from __future__ import annotations

import importlib.metadata
import re
import shutil
import subprocess
import sys
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from fresh_env import FreshEnv, make_fresh_env

from rliac_data.cli import main as data_main
from rliac_data.mcap.reader import open_dataset
from rliac_eval.cli import main as eval_main

EXAMPLE = Path(__file__).parent / "example"
#: Every registry that loads entry points: "module:ATTRIBUTE" by group.
REGISTRIES = {
    "rliac.converters": "rliac_data.converters:CONVERTERS",
    "rliac.writers": "rliac_data.converters:WRITERS",
    "rliac.exporters": "rliac_data.converters:EXPORTERS",
    "rliac.codecs": "rliac_data.annotations.formats:FORMATS",
    "rliac.methods": "rliac_eval.methods:METHODS",
    "rliac.generators": "rliac_eval.boxes.generators:GENERATORS",
    "rliac.strategies": "rliac_eval.exploration.strategies:STRATEGIES",
    "rliac.learners": "rliac_eval.exploration.learners:LEARNERS",
    "rliac.features": "rliac_eval.isl.features:FEATURES",
}
#: (CLI, subcommand words, plug-in name its --help must show).
HELP = (
    ("rliac-eval", ["saliency"], "center"),
    ("rliac-eval", ["predict"], "center"),
    ("rliac-eval", ["boxes"], "grid"),
    ("rliac-eval", ["exploration"], "greedy"),
    ("rliac-data", ["annotations", "export"], "npz"),
    ("rliac-data", ["annotations", "import"], "npz"),
    ("rliac-data", ["convert"], "npz-frames"),
)

#: ``cli(program, *args) -> (exit code, output)``.
Cli = Callable[..., tuple[int, str]]


def declared_entry_points() -> dict[str, list[tuple[str, str]]]:
    """Group -> (name, value) of the example's pyproject.toml."""
    doc = tomllib.loads((EXAMPLE / "pyproject.toml").read_text())
    return {g: list(eps.items()) for g, eps in doc["project"]["entry-points"].items()}


def _registry(target: str) -> Any:
    from rliac_data.cli.base import registry

    return registry(target)


def flat(text: str) -> str:
    """Help text with click's line wrapping undone (a wrapped ``npz-\\nframes`` joined)."""
    return re.sub(r"-\s+", "-", " ".join(text.split()))


@pytest.fixture
def in_process(monkeypatch: pytest.MonkeyPatch) -> Iterator[Cli]:
    """The example's entry points, seen by this process's registries."""
    declared = declared_entry_points()
    real = importlib.metadata.entry_points

    def entry_points(**params: Any) -> Any:
        group = params.get("group")
        if group in declared:
            return [importlib.metadata.EntryPoint(n, v, group) for n, v in declared[group]]
        return real(**params)

    monkeypatch.syspath_prepend(str(EXAMPLE / "src"))
    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    for target in REGISTRIES.values():
        _registry(target).refresh()

    def cli(program: str, *args: str) -> tuple[int, str]:
        main = eval_main if program == "rliac-eval" else data_main
        res = CliRunner().invoke(main, list(args))
        return res.exit_code, res.output

    yield cli
    monkeypatch.undo()
    for target in REGISTRIES.values():
        _registry(target).refresh()


def test_every_registry_reads_its_group() -> None:
    for group, target in REGISTRIES.items():
        assert _registry(target).group == group
    assert set(declared_entry_points()) <= set(REGISTRIES)


@pytest.fixture(scope="module")
def building(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small generated room (built-ins only), its frames also as an npz-frames folder."""
    root = tmp_path_factory.mktemp("plugins")
    base = root / "room.mcap"
    args = ["synth", str(base), "--building", "room", "--frames", "6", "--size", "80x60", "-q"]
    res = CliRunner().invoke(data_main, args)
    assert res.exit_code == 0, res.output
    folder = root / "npz-room" / "frames"
    folder.mkdir(parents=True)
    with open_dataset(base) as ds:
        cam = ds.camera
        (folder.parent / "camera.json").write_text(
            f'{{"width": {cam.width}, "height": {cam.height}, "fx": {cam.fx}, '
            f'"fy": {cam.fy}, "cx": {cam.cx}, "cy": {cam.cy}}}'
        )
        for k, f in enumerate(ds):
            np.savez(
                folder / f"{k:03d}.npz",
                rgb=f.rgb,
                depth_mm=f.depth_mm,
                stamp_ns=f.stamp_ns,
                gt_saliency=f.gt_saliency,
            )
        from rliac_data.annotations.truth import truth_file, truth_frame

        ann = truth_file(ds.info.dataset_name, cam.size, [truth_frame(f) for f in ds])
        ann.save(root / "room.ann.json")
    return base


def run_every_plugin(cli: Cli, base: Path, out: Path) -> None:
    """Each plug-in shows in its CLI's --help and runs through the CLI."""
    for program, words, name in HELP:
        code, text = cli(program, *words, "--help")
        assert code == 0, text
        assert name in flat(text), (program, words, text)

    code, text = cli(
        "rliac-eval", "saliency", str(base), "-b", "center", "--split", "all", "-o", str(out / "s")
    )
    assert code == 0, text
    assert "center" in text and list((out / "s").glob("saliency_*center*.json"))

    code, text = cli("rliac-eval", "predict", str(base), "-m", "center", "-o", str(out / "p"))
    assert code == 0 and "maps of center written" in text, text

    args = ["boxes", str(base), "-p", "grid", "--split", "all", "-o", str(out / "b")]
    code, text = cli("rliac-eval", *args, "--no-layer", "--mosaic-frames", "0", "-q")
    assert code == 0, text
    assert list((out / "b").glob("boxes_*grid*.json")), text

    args = ["exploration", "short-corridor", "-s", "greedy,random", "--runs", "1", "--steps", "6"]
    args += ["--size", "64x48", "--learner", "sgd", "--samples-per-frame", "20"]
    code, text = cli("rliac-eval", *args, "--out", str(out / "e"), "-q")
    assert code == 0, text
    assert (out / "e" / "exploration-greedy.json").is_file(), text

    ann, npz = base.with_name("room.ann.json"), out / "room.npz"
    code, text = cli("rliac-data", "annotations", "export", str(ann), "--format", "npz", str(npz))
    assert code == 0 and npz.is_file(), text
    again = out / "again.ann.json"
    args = ["annotations", "import", str(npz), "--dataset", str(base), "--into", str(again)]
    code, text = cli("rliac-data", *args)  # --format auto: the codec's detect() finds it
    assert code == 0, text

    folder = base.with_name("npz-room")
    code, text = cli("rliac-data", "convert", str(folder), str(out / "conv.mcap"))  # auto
    assert code == 0 and "npz-frames" in text, text


def test_plugins_in_process(in_process: Cli, building: Path, tmp_path: Path) -> None:
    run_every_plugin(in_process, building, tmp_path)
    from rliac_data.annotations.file import AnnotationFile

    before = AnnotationFile.load(building.with_name("room.ann.json"))
    after = AnnotationFile.load(tmp_path / "again.ann.json")
    assert sorted(after.frames) == sorted(before.frames)
    for name, frame in before.frames.items():
        np.testing.assert_array_equal(after.frames[name].mask(), frame.mask())
    with open_dataset(building) as src, open_dataset(tmp_path / "conv.mcap") as conv:
        assert len(conv) == len(src) and conv.info.source_format == "npz-frames"
        for a, b in zip(src, conv, strict=True):
            np.testing.assert_array_equal(a.rgb, b.rgb)
            np.testing.assert_array_equal(a.gt_saliency, b.gt_saliency)


@pytest.fixture(scope="module")
def installed(
    tmp_path_factory: pytest.TempPathFactory, built_dists: tuple[Path, Path]
) -> Iterator[Cli]:
    """The rliac wheel and the example distribution installed with pip into a new venv
    (its own, so the wheel test's environment stays plug-in free); commands run there."""
    where = tmp_path_factory.mktemp("plugin-env")
    env: FreshEnv = make_fresh_env(where, built_dists[0])
    source = shutil.copytree(EXAMPLE, where / "example")  # the build writes beside its sources
    built = subprocess.run(
        [sys.executable, "-m", "build", "--no-isolation", "--wheel", "-o", str(where / "dist"),
         str(source)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert built.returncode == 0, built.stdout[-2000:] + built.stderr[-2000:]
    (wheel,) = (where / "dist").glob("rliac_example_plugin-*.whl")
    env.install(wheel)

    def cli(program: str, *args: str) -> tuple[int, str]:
        done = env.run(env.bin(program), *args)
        return done.returncode, done.stdout + done.stderr

    yield cli


def test_plugins_installed_in_a_fresh_environment(
    installed: Cli, building: Path, tmp_path: Path
) -> None:
    code, text = installed("rliac-eval", "saliency", "--help")
    assert code == 0, text
    assert not [line for line in text.splitlines() if line.startswith("warning: ")], text
    run_every_plugin(installed, building, tmp_path)


def test_a_broken_plugin_is_one_warning_line_and_the_rest_runs(
    in_process: Cli, monkeypatch: pytest.MonkeyPatch
) -> None:
    real = importlib.metadata.entry_points  # the fixture's

    def entry_points(**params: Any) -> Any:
        eps = list(real(**params))
        if params.get("group") == "rliac.methods":
            eps += [
                importlib.metadata.EntryPoint("bms", "rliac_example_plugin:CenterBias", "x"),
                importlib.metadata.EntryPoint("nope", "rliac_no_such_module:X", "x"),
            ]
        return eps

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    _registry(REGISTRIES["rliac.methods"]).refresh()
    code, text = in_process("rliac-eval", "saliency", "--help")
    assert code == 0
    warnings_ = [line for line in text.splitlines() if line.startswith("warning: ")]
    assert len(warnings_) == 2, text
    assert "'bms'" in warnings_[0] and "taken by a built-in" in warnings_[0]
    assert "'nope'" in warnings_[1] and "ModuleNotFoundError" in warnings_[1]
    assert "center" in flat(text)
    from rliac_eval.methods import METHODS
    from rliac_eval.methods.bms import BMS

    assert METHODS.get("bms") is BMS
