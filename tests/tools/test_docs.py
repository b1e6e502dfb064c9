"""docs/ restates the code: schema tables and CLI help must match it (tools/docs.py)."""

from __future__ import annotations

import difflib
from types import ModuleType

from rliac_data import schema


def test_generated_docs_are_current(docs_tool: ModuleType) -> None:
    stale = docs_tool.stale()
    diff = "".join(
        "".join(
            list(
                difflib.unified_diff(
                    (text := p.read_text(encoding="utf-8")).splitlines(keepends=True),
                    docs_tool.render(text).splitlines(keepends=True),
                    str(p),
                    "generated now",
                )
            )[:40]
        )
        for p in stale
    )
    assert not stale, f"regenerate with `make docs` (python tools/docs.py): {stale}\n{diff}"


def test_schema_doc_lists_every_topic_and_key(docs_tool: ModuleType) -> None:
    text = (docs_tool.DOCS / "schema.md").read_text()
    for topic in (*schema.TOPICS, *schema.TOPIC_PATTERNS):
        assert f"| `{topic.name}` | `{topic.msgtype}` |" in text
    for key in schema.METADATA_KEYS:
        assert f"| `{key.name}` |" in text
    for value in (schema.SALIENT, schema.UNDETERMINED, schema.UNAVAILABLE, schema.GT_IGNORE):
        assert f"| {value} |" in text


def test_render_rewrites_a_stale_block(docs_tool: ModuleType) -> None:
    text = "x\n<!-- generated: labels -->\nold\n<!-- end generated -->\ny\n"
    out = docs_tool.render(text)
    assert "old" not in out and "| segmentation | 125 | undetermined |" in out


def test_cli_reference_has_every_command_of_both_clis(docs_tool: ModuleType) -> None:
    from rliac_data.cli import main as data_main
    from rliac_eval.cli import main as eval_main

    text = docs_tool.cli_reference()
    for prog, group in (("rliac-data", data_main), ("rliac-eval", eval_main)):
        for name in group.commands:
            assert f"### `{prog} {name}`" in text


def test_cli_reference_does_not_depend_on_earlier_calls(docs_tool: ModuleType) -> None:
    """A user's call of a command caches its help option; the reference must not change."""
    from click.testing import CliRunner

    from rliac_data.cli import main as data_main
    from rliac_eval.cli import main as eval_main

    before = docs_tool.cli_reference()
    for group, name in ((data_main, "info"), (eval_main, "report")):
        result = CliRunner().invoke(group, [name, "-h"])
        assert result.exit_code == 0 and "-h, --help" in result.output
    assert docs_tool.cli_reference() == before
    assert "  -h, --help " in before and "\n  --help " not in before
