"""`pip install .` works, not only `-e`: build the wheel, install it in a fresh venv, import all."""

from __future__ import annotations

import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SOURCE_PACKAGES = {
    "rliac_data": "rliac_data",
    "rliac_eval": "rliac_eval",
    "converters": "rliac_data.converters",
    "annotations": "rliac_data.annotations",
}


def _tree_modules() -> set[str]:
    out = set()
    for folder, name in SOURCE_PACKAGES.items():
        for py in (ROOT / folder).rglob("*.py"):
            rel = py.relative_to(ROOT / folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            out.add(".".join([name, *parts]))
    return out


def _sources(dest: Path) -> Path:
    """What a build reads, copied: the checkout's build/ keeps files that were moved
    or deleted since, which a wheel built in place would ship."""
    dest.mkdir()
    for name in ("pyproject.toml", "setup.py", "README.md"):
        shutil.copy2(ROOT / name, dest / name)
    for folder in SOURCE_PACKAGES:
        shutil.copytree(ROOT / folder, dest / folder, ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def test_wheel_installs_and_imports_every_module(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    source = _sources(tmp_path / "src")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(dist),
            str(source),
        ],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (wheel,) = dist.glob("rliac-*.whl")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
    modules = {
        n.removesuffix(".py").removesuffix("/__init__").replace("/", ".")
        for n in names
        if n.endswith(".py")
    }
    assert modules == _tree_modules(), modules ^ _tree_modules()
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

    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=False)
    python = env_dir / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # dependencies come from the project venv as a plain path (no .pth processing, so the
    # editable install of rliac there stays invisible); rliac itself only from the wheel
    Path(site, "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    with zipfile.ZipFile(wheel) as z:
        z.extractall(site)
    script = (
        "import importlib, sys\n"
        f"mods = {sorted(modules)!r}\n"
        "for m in mods: importlib.import_module(m)\n"
        "import rliac_data, rliac_data.converters\n"
        f"assert rliac_data.__file__.startswith({site!r}), rliac_data.__file__\n"
        "from rliac_data.mcap.typestore import typestore\n"
        "assert 'vision_msgs/msg/Detection2DArray' in typestore().types\n"
        "from rliac_data.converters import ensta, washington, ciptadi, rliac_folder\n"
        "for fmt in (ensta, washington, ciptadi, rliac_folder): fmt.load_profile()\n"
        "from rliac_data.converters.ensta.profiles import BUILTIN, builtin\n"
        "for name in BUILTIN: builtin(name)\n"
        "from rliac_data.segmentation import SegmentationParams\n"
        "SegmentationParams.profile('floor'); SegmentationParams.profile('tabletop')\n"
        "print(len(mods))\n"
    )
    out = subprocess.run(
        [str(python), "-I", "-c", script], capture_output=True, text=True, timeout=300, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert int(out.stdout.strip()) == len(modules)
