"""The version of rliac, in a module of its own so that core modules can read it.

A submodule that imported it from ``rliac_data`` would import back from the
package ``__init__`` that imports it (an import cycle).
"""

from __future__ import annotations

__version__ = "0.1.0"

__all__ = ["__version__"]
