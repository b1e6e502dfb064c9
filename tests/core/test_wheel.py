"""What a user installs: `python -m build` makes a wheel and an sdist, and the wheel, installed
into a fresh venv outside the checkout, imports every module and runs the main commands."""

from __future__ import annotations

import re
import signal
import subprocess
import tarfile
import urllib.request
import zipfile
from pathlib import Path

from fresh_env import ROOT, SOURCE_PACKAGES, FreshEnv

from rliac_data.version import commit


def _tree_modules() -> set[str]:
    out = set()
    for folder, name in SOURCE_PACKAGES.items():
        for py in (ROOT / folder).rglob("*.py"):
            rel = py.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out.add(".".join([name, *parts]))
    return out


def _wheel_modules(wheel: Path) -> set[str]:
    with zipfile.ZipFile(wheel) as z:
        return {
            n.removesuffix(".py").removesuffix("/__init__").replace("/", ".")
            for n in z.namelist()
            if n.endswith(".py")
        }


def test_the_wheel_and_sdist_hold_every_module_and_data_file(
    built_dists: tuple[Path, Path],
) -> None:
    wheel, sdist = built_dists
    assert _wheel_modules(wheel) == _tree_modules(), _wheel_modules(wheel) ^ _tree_modules()
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        recorded = z.read("rliac_data/_commit.txt").decode().strip()
    assert not any(
        n.startswith(("converters/", "annotations/", "tests/", "tools/", "benchmarks/"))
        for n in names
    )
    assert "rliac_data/mcap/msgdefs/vision_msgs/Detection2D.msg" in names
    assert "rliac_data/py.typed" in names
    for camera in ("realsense", "azure_kinect", "orbbec", "oak_d", "zed", "kinect2"):
        assert f"rliac_data/converters/ensta/cameras/{camera}.toml" in names
    for page in ("annotator.html", "annotator.js", "annotator.css"):  # the annotator's page
        assert f"rliac_data/annotations/{page}" in names
    assert recorded == commit()  # built from this checkout, so its commit
    with tarfile.open(sdist) as t:
        members = {m.split("/", 1)[1] for m in t.getnames() if "/" in m}
    assert {"pyproject.toml", "setup.py", "README.md", "rliac_data/_commit.txt"} <= members


def test_the_installed_wheel_imports_every_module(fresh_env: FreshEnv) -> None:
    modules = sorted(_tree_modules())
    script = (
        "import importlib\n"
        f"mods = {modules!r}\n"
        "for m in mods: importlib.import_module(m)\n"
        "import rliac_data\n"
        "from rliac_data.mcap.typestore import typestore\n"
        "assert 'vision_msgs/msg/Detection2DArray' in typestore().types\n"
        "from rliac_data.converters import ensta, washington, ciptadi, rliac_folder\n"
        "for fmt in (ensta, washington, ciptadi, rliac_folder): fmt.load_profile()\n"
        "from rliac_data.converters.ensta.profiles import BUILTIN, builtin\n"
        "for name in BUILTIN: builtin(name)\n"
        "from rliac_data.segmentation import SegmentationParams\n"
        "SegmentationParams.profile('floor'); SegmentationParams.profile('tabletop')\n"
        "print(rliac_data.__file__, len(mods))\n"
    )
    out = fresh_env.run(fresh_env.python, "-I", "-c", script)
    assert out.returncode == 0, out.stderr[-3000:]
    where, count = out.stdout.split()
    assert Path(where).is_relative_to(fresh_env.root) and int(count) == len(modules)


def test_the_installed_wheel_runs_the_main_commands(fresh_env: FreshEnv) -> None:
    data, evaluate = fresh_env.bin("rliac-data"), fresh_env.bin("rliac-eval")
    for cli, prog in ((data, "rliac-data"), (evaluate, "rliac-eval")):
        version = fresh_env.run(cli, "--version")
        assert (
            version.returncode == 0
            and version.stdout.strip() == f"{prog} 0.1.0 (commit {commit()})"
        )
    small = ("--building", "room", "--frames", "6", "--size", "160x120", "-q")
    steps = [
        (data, "synth", "room.mcap", *small),
        (data, "synth", "bag", *small, "--format", "ensta-rosbag"),
        (data, "convert", "bag/desk_1.bag", "robot.mcap", "-q"),
        (evaluate, "saliency", "room.mcap", "--builtin", "bms", "--out", "results", "-q"),
    ]
    for step in steps:
        done = fresh_env.run(*step)
        assert done.returncode == 0, (step, done.stdout[-1500:], done.stderr[-1500:])
    assert list((fresh_env.cwd / "results").glob("*.json"))

    proc = subprocess.Popen(
        [str(data), "annotate", "robot.mcap", "--out", "a.json", "--select", "1",
         "--bootstrap", "none", "--no-browser", "-q"],
        cwd=fresh_env.cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        assert proc.stdout is not None
        url = next(
            (ln.split(" ", 1)[1].strip() for ln in proc.stdout if ln.startswith("annotator: ")), ""
        )
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/\?token=[\w-]+", url), url
        with urllib.request.urlopen(url, timeout=20) as page:
            html = page.read().decode()
        script = re.search(r'src="([^"]*annotator\.js[^"]*)"', html)
        assert script is not None, html[:500]
        base = url.split("/?", 1)[0]
        with urllib.request.urlopen(f"{base}/{script.group(1).lstrip('/')}", timeout=20) as js:
            assert len(js.read()) > 1000  # the annotator's script is in the wheel and served
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
