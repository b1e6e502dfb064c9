"""Import contracts (pyproject.toml [tool.importlinter]) hold, and each one catches a violation."""

from __future__ import annotations

import tomllib
from pathlib import Path
from types import ModuleType

import grimp
import pytest

ROOT = Path(__file__).resolve().parents[2]
IDS = [
    c["id"]
    for c in tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["importlinter"][
        "contracts"
    ]
]

#: Per contract id, modules that break it: dotted name -> source, and the lines
#: import-linter must report. Imports sit inside functions and TYPE_CHECKING
#: blocks too, which count as much as module-level ones.
VIOLATIONS: dict[str, tuple[dict[str, str], list[str]]] = {
    "core": (
        {
            "rliac_data.probe_core": "def f():\n    from rliac_eval import metrics\n",
            "rliac_data.mcap.probe_core": (
                "from typing import TYPE_CHECKING\n"
                "if TYPE_CHECKING:\n    from rliac_data.cli import base\n"
            ),
            # outside the core: may import what the core may not
            "rliac_data.cli.probe_ok": "import rliac_data.converters\nimport rliac_eval\n",
        },
        [
            "rliac_data.probe_core -> rliac_eval.metrics (l.2)",
            "rliac_data.mcap.probe_core -> rliac_data.cli.base (l.3)",
        ],
    ),
    "annotations": (
        {"rliac_data.annotations.probe": "import rliac_data.converters\n"},
        ["rliac_data.annotations.probe -> rliac_data.converters (l.1)"],
    ),
    "converters": (
        {"rliac_data.converters.probe": "import rliac_eval.metrics\n"},
        ["rliac_data.converters.probe -> rliac_eval.metrics (l.1)"],
    ),
    "readers": (
        {
            "rliac_data.converters.probe_fmt.read": (
                "from rliac_data.synth import generate\n"
                "from rliac_data.converters.probe_fmt import helpers\n"
            ),
            "rliac_data.converters.probe_fmt.helpers": "import rliac_data.synth.labels\n",
            # the native writer may use the generator
            "rliac_data.converters.probe_fmt.write": "import rliac_data.synth\n",
        },
        [
            "rliac_data.converters.probe_fmt.read -> rliac_data.synth (l.1)",
            "rliac_data.converters.probe_fmt.read -> rliac_data.converters.probe_fmt.helpers (l.2)",
        ],
    ),
    "generator": (
        {
            "rliac_data.mcap.probe_gen": "from rliac_data.synth import generate\n",
            "rliac_data.annotations.probe_gen": "def f():\n    import rliac_data.synth.labels\n",
            # the generator itself, the CLI and native writers may
            "rliac_data.synth.probe_ok": "import rliac_data.synth.labels\n",
            "rliac_data.cli.probe_gen": "import rliac_data.synth\n",
            "rliac_data.converters.probe_gen.write": "import rliac_data.synth\n",
        },
        [
            "rliac_data.annotations.probe_gen -> rliac_data.synth.labels (l.2)",
            "rliac_data.mcap.probe_gen -> rliac_data.synth (l.1)",
        ],
    ),
    "no-dev-code": (
        {
            "rliac_data.probe_dev": "import tests.conftest\nimport benchmarks._common\n",
            "rliac_eval.probe_dev": "from conftest import make_frames\nimport tools.docs\n",
        },
        [
            "rliac_data.probe_dev -> tests (l.1)",
            "rliac_data.probe_dev -> benchmarks (l.2)",
            "rliac_eval.probe_dev -> conftest (l.1)",
            "rliac_eval.probe_dev -> tools (l.2)",
        ],
    ),
    "private": (
        {
            "rliac_data.synth._probe_secret": "",
            "rliac_data.converters.probe_private": "from rliac_data.synth import _probe_secret\n",
            # a package's own private helpers are fine, however deep the importer
            "rliac_data.synth.probe_friend": "from rliac_data.synth import _probe_secret\n",
            "rliac_data.synth.probe_deep.inner": "import rliac_data.synth._probe_secret\n",
        },
        ["rliac_data.converters.probe_private -> rliac_data.synth._probe_secret (l.1)"],
    ),
    "acyclic": (
        {
            "rliac_data.probe_a": "from rliac_data import probe_b\n",
            "rliac_data.probe_b": "def f():\n    import rliac_data.probe_a\n",
            # a submodule importing back from the __init__ that imports it
            "rliac_data.probe_pkg": "from rliac_data.probe_pkg.child import X\n",
            "rliac_data.probe_pkg.child": "from rliac_data.probe_pkg import Y\nX = 1\n",
            # an __init__ importing its own submodule is not a cycle
            "rliac_data.probe_ok": "from rliac_data.probe_ok.child import X\n",
            "rliac_data.probe_ok.child": "X = 1\n",
        },
        [
            "rliac_data.probe_a -> rliac_data.probe_b (l.1)",
            "rliac_data.probe_b -> rliac_data.probe_a (l.2)",
            "rliac_data.probe_pkg -> rliac_data.probe_pkg.child (l.1)",
            "rliac_data.probe_pkg.child -> rliac_data.probe_pkg (l.1)",
        ],
    ),
}


def _write(staged: Path, modules: dict[str, str]) -> None:
    for name, source in modules.items():
        parts = name.split(".")
        package = staged.joinpath(*parts)
        # a module is a package when another probe lives inside it
        if any(other.startswith(name + ".") for other in modules):
            path = package / "__init__.py"
        else:
            path = package.with_suffix(".py")
        path.parent.mkdir(parents=True, exist_ok=True)
        for parent in path.relative_to(staged).parents:
            init = staged / parent / "__init__.py"
            if parent != Path(".") and not init.exists():
                init.write_text("")
        path.write_text(source)


@pytest.fixture(scope="session")
def staged(tmp_path_factory: pytest.TempPathFactory, contracts: ModuleType) -> Path:
    return contracts.stage(tmp_path_factory.mktemp("staged"))


def test_every_contract_has_a_proof() -> None:
    assert sorted(VIOLATIONS) == sorted(IDS)


def test_staged_tree_is_the_wheel_layout(staged: Path, contracts: ModuleType) -> None:
    sources = {
        name: sorted(p.relative_to(folder) for p in folder.rglob("*.py"))
        for name, folder in contracts.package_dirs().items()
    }
    assert {"rliac_data", "rliac_eval", "rliac_data.converters", "rliac_data.annotations"} <= set(
        sources
    )
    for name, files in sources.items():
        target = staged.joinpath(*name.split("."))
        assert files and all((target / f).is_file() for f in files), name


@pytest.mark.parametrize("contract", IDS)
def test_contract_holds(staged: Path, contracts: ModuleType, contract: str) -> None:
    result = contracts.lint(staged, [contract])
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize("contract", IDS)
def test_contract_catches_a_violation(tmp_path: Path, contracts: ModuleType, contract: str) -> None:
    probes, expected = VIOLATIONS[contract]
    staged = contracts.stage(tmp_path)
    _write(staged, probes)
    result = contracts.lint(staged, [contract])
    report = result.stdout
    assert result.returncode == 1, report + result.stderr
    reported = {line[2:].strip() for line in report.splitlines() if line.startswith("- ")}
    probe_lines = {r for r in reported if "probe" in r}
    assert probe_lines == set(expected), report


def test_find_cycles_by_hand(contracts: ModuleType) -> None:
    find = contracts.find_cycles
    assert find([("a", "b"), ("b", "c")]) == []
    assert find([("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]) == [
        [("a", "b"), ("b", "c"), ("c", "a")]
    ]
    assert find([("a", "a")]) == [[("a", "a")]]
    two = find([("a", "b"), ("b", "a"), ("x", "y"), ("y", "x"), ("b", "x")])
    assert two == [[("a", "b"), ("b", "a")], [("x", "y"), ("y", "x")]]


def _contract(cls: type, **options: object) -> object:
    return cls("probe", {}, {k: v for k, v in options.items()})


def test_core_contract_on_a_synthetic_graph(contracts: ModuleType) -> None:
    graph = grimp.ImportGraph()
    for importer, imported in [
        ("pkg.a", "pkg.b"),  # core -> core
        ("pkg.b", "pkg.cli.main"),  # core -> outside: illegal
        ("pkg.cli.main", "other.x"),  # outside -> forbidden: allowed
        ("pkg", "other"),  # the package's own __init__ is core: illegal
        ("pkg.a", "numpy"),
    ]:
        graph.add_import(importer=importer, imported=imported, line_number=7, line_contents="")
    graph.add_module("pkg.cli")
    check = _contract(
        contracts.CoreContract,
        package="pkg",
        outside=["pkg.cli"],
        forbidden_modules=["other", "pkg.cli"],
    ).check(graph, verbose=False)
    assert not check.kept
    assert check.metadata["illegal"] == [("pkg", "other", "7"), ("pkg.b", "pkg.cli.main", "7")]


def test_core_contract_refuses_an_outside_package_that_is_not_forbidden(
    contracts: ModuleType,
) -> None:
    from importlinter.domain.contract import InvalidContractOptions

    with pytest.raises(InvalidContractOptions):
        _contract(
            contracts.CoreContract, package="pkg", outside=["pkg.cli"], forbidden_modules=["other"]
        )
