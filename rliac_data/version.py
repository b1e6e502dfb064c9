"""The version of rliac, in a module of its own so that core modules can read it.

A submodule that imported it from ``rliac_data`` would import back from the
package ``__init__`` that imports it (an import cycle).
"""

from __future__ import annotations

import subprocess
from pathlib import Path

__version__ = "0.1.0"

#: Written into built wheels and sdists by setup.py: the git commit they were built from.
COMMIT_FILE = "_commit.txt"


def commit() -> str | None:
    """The git commit this code is: the checkout's HEAD (``+dirty`` with uncommitted changes)
    for an editable install, the commit recorded at build time for a wheel, None otherwise."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--show-toplevel", "HEAD"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.split()  # fmt: skip
        if len(head) == 2 and here.is_relative_to(head[0]):
            dirty = subprocess.run(
                ["git", "-C", head[0], "diff", "--quiet", "HEAD", "--"], timeout=10
            ).returncode
            return head[1][:12] + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    recorded = here / COMMIT_FILE
    return recorded.read_text().strip() or None if recorded.is_file() else None


def describe() -> str:
    """``0.1.0 (commit 1f31389abcde)``, or the version alone when no commit is known."""
    found = commit()
    return f"{__version__} (commit {found})" if found else __version__


__all__ = ["__version__", "commit", "describe"]
