"""docs/ restates the code: schema tables and CLI help must match it."""

from __future__ import annotations

from rliac_data import docs, schema


def test_generated_docs_are_current() -> None:
    stale = docs.stale()
    assert not stale, f"regenerate with `python -m rliac_data.docs`: {stale}"


def test_schema_doc_lists_every_topic_and_key() -> None:
    text = (docs.DOCS / "schema.md").read_text()
    for topic in schema.TOPICS:
        assert f"| `{topic.name}` | `{topic.msgtype}` |" in text
    for key in schema.METADATA_KEYS:
        assert f"| `{key.name}` |" in text
    for value in (schema.SALIENT, schema.UNDETERMINED, schema.UNAVAILABLE, schema.GT_IGNORE):
        assert f"| {value} |" in text


def test_render_rewrites_a_stale_block() -> None:
    text = "x\n<!-- generated: labels -->\nold\n<!-- end generated -->\ny\n"
    out = docs.render(text)
    assert "old" not in out and "| segmentation | 125 | undetermined |" in out
