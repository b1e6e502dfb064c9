"""Check the import contracts of pyproject.toml ``[tool.importlinter]`` on the installed layout.

``converters/`` and ``annotations/`` install as ``rliac_data.converters`` and
``rliac_data.annotations`` (``[tool.setuptools] package-dir``). grimp, which
builds import-linter's graph, finds a package's modules by walking its folder,
so on the checkout it would miss both. :func:`stage` copies the Python files
into the layout of the wheel and :func:`lint` runs ``lint-imports`` there.

This module also holds the two contract types that import-linter lacks
(:class:`CoreContract`, :class:`AcyclicModulesContract`); the configuration
names them through ``contract_types``.

Usage::

    python tools/import_contracts.py [--contract ID]...
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import tomllib
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import grimp
import networkx as nx
from importlinter import Contract, ContractCheck, fields, output
from importlinter.domain.contract import InvalidContractOptions

ROOT = Path(__file__).resolve().parents[1]


def _pyproject(root: Path) -> dict[str, Any]:
    with (root / "pyproject.toml").open("rb") as f:
        return tomllib.load(f)


def package_dirs(root: Path = ROOT) -> dict[str, Path]:
    """Source folder of every installed package: dotted name -> folder, parents first.

    The root packages are those of ``[tool.importlinter] root_packages``; the
    mapped ones come from ``[tool.setuptools] package-dir``, as setup.py maps them.
    """
    config = _pyproject(root)
    roots = config["tool"]["importlinter"]["root_packages"]
    dirs = {name: root / name for name in roots}
    mapped = config["tool"]["setuptools"].get("package-dir", {})
    dirs.update({name: root / folder for name, folder in mapped.items() if name})
    return dict(sorted(dirs.items(), key=lambda item: item[0].count(".")))


def stage(dest: Path, root: Path = ROOT) -> Path:
    """Copy the ``.py`` files of every package into ``dest`` as the wheel lays them out."""
    for name, folder in package_dirs(root).items():
        target = dest.joinpath(*name.split("."))
        for py in folder.rglob("*.py"):
            rel = py.relative_to(folder)
            if "__pycache__" in rel.parts:
                continue
            out = target / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(py, out)
    return dest


def lint(
    staged: Path, contracts: Sequence[str] = (), root: Path = ROOT
) -> subprocess.CompletedProcess[str]:
    """Run ``lint-imports`` with the contracts of ``root``'s pyproject.toml on a staged tree.

    It runs in a fresh interpreter whose working folder is ``staged``, so that
    grimp finds the staged packages before the editable install of the checkout.
    """
    env = dict(os.environ)
    # the contract types of this module; the staged tree stays first (lint-imports puts cwd first)
    env["PYTHONPATH"] = os.pathsep.join(
        filter(None, [str(Path(__file__).parent), env.get("PYTHONPATH")])
    )
    env["NO_COLOR"] = "1"
    env["COLUMNS"] = "200"  # one import a line: rich wraps to the terminal otherwise
    command = [
        sys.executable,
        "-c",
        "import sys; from importlinter.cli import lint_imports_command; "
        "sys.exit(lint_imports_command())",
        str(root / "pyproject.toml"),
        "--no-cache",
        "--no-logo",
    ]
    for contract in contracts:
        command += ["--contract", contract]
    return subprocess.run(
        command, cwd=staged, env=env, capture_output=True, text=True, timeout=300, check=False
    )


def _line_numbers(graph: grimp.ImportGraph, importer: str, imported: str) -> str:
    details = graph.get_import_details(importer=importer, imported=imported)
    return ", ".join(str(d["line_number"]) for d in details) or "?"


def _modules_of(graph: grimp.ImportGraph, packages: Iterable[str]) -> set[str]:
    out: set[str] = set()
    for package in packages:
        if package not in graph.modules:
            raise ValueError(f"module {package!r} is not in the import graph")
        out |= {package, *graph.find_descendants(package)}
    return out


class CoreContract(Contract):
    """A package minus some subpackages (its core) imports none of the forbidden modules.

    Configuration options:
        - package: the package whose core is checked (with its descendants).
        - outside: subpackages that are not part of the core (with their descendants).
        - forbidden_modules: packages the core must not import (with their descendants);
          they must include every ``outside`` package.

    Only direct imports are checked, which is exact here: a chain from the
    core to a forbidden module leaves the core either into a forbidden module
    (``outside`` is forbidden) or from a core module that imports it directly.
    """

    type_name = "core"

    package = fields.ModuleField()
    outside = fields.ListField(subfield=fields.ModuleField(), default=[])
    forbidden_modules = fields.ListField(subfield=fields.ModuleField())

    def _names(self, field: str) -> list[str]:
        value = getattr(self, field)
        return [m.name for m in value] if isinstance(value, list) else [value.name]

    def validate(self) -> None:
        forbidden = self._names("forbidden_modules")
        loose = [
            m
            for m in self._names("outside")
            if not any(m == f or m.startswith(f + ".") for f in forbidden)
        ]
        if loose:
            raise InvalidContractOptions(
                {"outside": f"must be forbidden too, or indirect imports escape: {loose}"}
            )

    def check(self, graph: grimp.ImportGraph, verbose: bool, **kwargs: Any) -> ContractCheck:
        forbidden = _modules_of(graph, self._names("forbidden_modules"))
        core = _modules_of(graph, self._names("package")) - _modules_of(
            graph, self._names("outside")
        )
        illegal = sorted(
            (importer, imported, _line_numbers(graph, importer, imported))
            for importer in core
            for imported in graph.find_modules_directly_imported_by(importer)
            if imported in forbidden
        )
        return ContractCheck(kept=not illegal, metadata={"illegal": illegal})

    def render_broken_contract(self, check: ContractCheck) -> None:
        output.print_error("Core modules import forbidden modules:", bold=False)
        output.new_line()
        for importer, imported, lines in check.metadata["illegal"]:
            output.print_error(f"- {importer} -> {imported} (l.{lines})", bold=False)
        output.new_line()


class AcyclicModulesContract(Contract):
    """No import cycle among the modules of the root packages.

    Every import counts (inside functions and ``TYPE_CHECKING`` blocks too).
    A package ``__init__`` importing its own submodules is not a cycle; a
    submodule importing back from the ``__init__`` that imports it is.

    Configuration options: none.
    """

    type_name = "acyclic_modules"

    def check(self, graph: grimp.ImportGraph, verbose: bool, **kwargs: Any) -> ContractCheck:
        cycles = find_cycles(
            (importer, imported)
            for importer in graph.modules
            if not graph.is_module_squashed(importer)
            for imported in graph.find_modules_directly_imported_by(importer)
            if not graph.is_module_squashed(imported)
        )
        described = [[(a, b, _line_numbers(graph, a, b)) for a, b in cycle] for cycle in cycles]
        return ContractCheck(kept=not cycles, metadata={"cycles": described})

    def render_broken_contract(self, check: ContractCheck) -> None:
        output.print_error("Import cycles (one per strongly connected group):", bold=False)
        output.new_line()
        for cycle in check.metadata["cycles"]:
            for importer, imported, lines in cycle:
                output.print_error(f"- {importer} -> {imported} (l.{lines})", bold=False)
            output.new_line()


def find_cycles(imports: Iterable[tuple[str, str]]) -> list[list[tuple[str, str]]]:
    """One cycle (as its imports, in order) per strongly connected group of modules.

    Args:
        imports: (importer, imported) pairs of module names.
    """
    graph = nx.DiGraph()
    graph.add_edges_from(imports)
    cycles = []
    for group in nx.strongly_connected_components(graph):
        sub = graph.subgraph(group)
        if len(group) > 1 or sub.number_of_edges():
            start = min(group)
            cycles.append([(str(a), str(b)) for a, b in nx.find_cycle(sub, start)])
    return sorted(cycles)


def main(argv: Sequence[str] | None = None) -> int:
    """Stage the checkout, lint it and print import-linter's report; 1 if a contract is broken."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--contract", action="append", default=[], help="only this contract id")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="rliac-imports-") as tmp:
        result = lint(stage(Path(tmp)), args.contract)
    sys.stdout.write(result.stdout)
    sys.stderr.write(result.stderr)
    return result.returncode


if __name__ == "__main__":
    sys.exit(main())
