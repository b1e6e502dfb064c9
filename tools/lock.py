"""The dependency lock (requirements.txt): what it pins, and whether others agree with it.

The lock is pip-compile's output over pyproject.toml with every extra (``make lock``). Two
checks read it:

- ``python tools/lock.py pyproject``: every requirement of pyproject.toml (dependencies and
  extras) is pinned in the lock at a version its specifier admits, and every package the lock
  says comes straight from pyproject.toml is still asked for there (tests/tools/test_lock.py);
- ``python tools/lock.py venv [--remove-extra]``: the running interpreter's environment holds
  exactly the lock's pins (scripts/setup.sh runs it after installing; ``--remove-extra``
  uninstalls what the lock does not name, so an old venv cannot keep a stale package).

Exit 1 with one line per disagreement.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tomllib
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parents[1]
LOCK = ROOT / "requirements.txt"
PYPROJECT = ROOT / "pyproject.toml"
PROJECT = "rliac"

_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==(\S+?)(?:\s|\\|$)")
_VIA = re.compile(r"^\s+#\s+(?:via\s+)?(.+?)\s*$")


def read_lock(path: Path = LOCK) -> dict[str, tuple[Version, tuple[str, ...]]]:
    """Pinned packages of a pip-compile file: canonical name -> (version, what asks for it)."""
    pins: dict[str, tuple[Version, tuple[str, ...]]] = {}
    current: str | None = None
    via: list[str] = []
    for line in path.read_text().splitlines():
        pin = _PIN.match(line)
        if pin:
            if current is not None:
                pins[current] = (pins[current][0], tuple(via))
            current, via = canonicalize_name(pin.group(1)), []
            pins[current] = (Version(pin.group(2)), ())
            continue
        asked = _VIA.match(line)
        if current is not None and asked and asked.group(1) != "via":
            via.append(asked.group(1))
    if current is not None:
        pins[current] = (pins[current][0], tuple(via))
    return pins


def project_requirements(path: Path = PYPROJECT) -> list[Requirement]:
    """Every requirement of pyproject.toml: dependencies and every optional extra."""
    project = tomllib.loads(path.read_text())["project"]
    texts: list[str] = list(project.get("dependencies", []))
    for extra in project.get("optional-dependencies", {}).values():
        texts += extra
    return [Requirement(t) for t in texts]


def pyproject_disagreements(
    requirements: Iterable[Requirement], pins: dict[str, tuple[Version, tuple[str, ...]]]
) -> list[str]:
    """Where pyproject.toml and the lock disagree, one line each (empty: they agree)."""
    out = []
    asked: set[str] = set()
    for req in requirements:
        name = canonicalize_name(req.name)
        asked.add(name)
        if name not in pins:
            out.append(f"{req.name}: asked for in pyproject.toml ({req}), not in the lock")
        elif not req.specifier.contains(pins[name][0], prereleases=True):
            out.append(f"{req.name}: the lock pins {pins[name][0]}, pyproject.toml asks {req}")
    for pinned, (version, via) in sorted(pins.items()):
        direct = any(v.startswith(f"{PROJECT} (pyproject.toml)") for v in via)
        if direct and pinned not in asked:
            out.append(
                f"{pinned}=={version}: the lock has it from pyproject.toml, which no longer asks for it"
            )
    return out


def venv_disagreements(
    pins: dict[str, tuple[Version, tuple[str, ...]]], installed: dict[str, Version]
) -> tuple[list[str], list[str]]:
    """(lines saying what differs from the lock, names installed that the lock does not pin)."""
    out = []
    for name, (version, _) in sorted(pins.items()):
        have = installed.get(name)
        if have is None:
            out.append(f"{name}: the lock pins {version}, not installed")
        elif have != version:
            out.append(f"{name}: the lock pins {version}, {have} is installed")
    extra = sorted(set(installed) - set(pins) - {canonicalize_name(PROJECT)})
    return out, extra


def _installed() -> dict[str, Version]:
    return {
        canonicalize_name(d.metadata["Name"]): Version(d.version)
        for d in metadata.distributions()
        if d.metadata["Name"]
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["pyproject", "venv"])
    parser.add_argument("--lock", type=Path, default=LOCK)
    parser.add_argument("--remove-extra", action="store_true", help="uninstall unlocked packages")
    args = parser.parse_args(argv)
    pins = read_lock(args.lock)
    if args.what == "pyproject":
        bad = pyproject_disagreements(project_requirements(), pins)
    else:
        bad, extra = venv_disagreements(pins, _installed())
        if extra and args.remove_extra:
            print(f"setup: removing what the lock does not pin: {' '.join(extra)}", file=sys.stderr)
            subprocess.run(
                [sys.executable, "-m", "pip", "uninstall", "-q", "-y", *extra], check=True
            )
        elif extra:
            bad += [f"{name}: installed, not in the lock" for name in extra]
    for line in bad:
        print(f"lock: {line}", file=sys.stderr)
    if not bad:
        print(f"lock: {args.what} agrees with {args.lock.name} ({len(pins)} pins)", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
