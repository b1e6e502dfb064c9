"""Generate the parts of docs/ that restate code: schema tables and CLI help.

``python tools/docs.py`` (``make docs``) rewrites them; a test fails when they
are stale. Generated parts sit between ``<!-- generated: NAME -->`` and
``<!-- end generated -->`` markers; the prose around them is hand-written.
The tables come from :mod:`rliac_data.schema`, the CLI reference from the
``--help`` of every command of ``rliac-data`` and ``rliac-eval``. This script
needs a checkout (it rewrites docs/ beside it), so it is not part of the
installed package.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import click

from rliac_data import schema
from rliac_data.cli import main as data_main
from rliac_eval.cli import main as eval_main

#: docs/ of the checkout this script sits in.
DOCS = Path(__file__).resolve().parents[1] / "docs"
_BLOCK = re.compile(r"(<!-- generated: (\S+) -->\n)(.*?)(<!-- end generated -->)", re.S)


def topics_table() -> str:
    """Markdown table of every fixed topic, then the topics named by a pattern."""
    rows = ["| topic | type | content | latched |", "|---|---|---|---|"]
    for t in (*schema.TOPICS, *schema.TOPIC_PATTERNS):
        rows.append(f"| `{t.name}` | `{t.msgtype}` | {t.content} | {'yes' if t.latched else ''} |")
    return "\n".join(rows) + "\n"


def labels_table() -> str:
    """Markdown table of label values."""
    rows = ["| image | value | meaning |", "|---|---|---|"]
    for topic, name, value in (
        ("segmentation", "salient", schema.SALIENT),
        ("segmentation", "not salient", schema.NOT_SALIENT),
        ("segmentation", "undetermined", schema.UNDETERMINED),
        ("segmentation", "unavailable", schema.UNAVAILABLE),
        ("ground truth", "salient", schema.GT_SALIENT),
        ("ground truth", "not salient", schema.GT_NOT_SALIENT),
        ("ground truth", "ignore", schema.GT_IGNORE),
    ):
        rows.append(f"| {topic} | {value} | {name} |")
    return "\n".join(rows) + "\n"


def metadata_table() -> str:
    """Markdown table of the ``rliac`` metadata keys."""
    rows = ["| key | value |", "|---|---|"]
    rows += [f"| `{k.name}` | {k.content} |" for k in schema.METADATA_KEYS]
    return "\n".join(rows) + "\n"


def container_table() -> str:
    """Markdown table of the MCAP container settings."""
    rows = ["| setting | value |", "|---|---|"]
    for name, value in (
        ("profile", schema.PROFILE),
        ("schema encoding", schema.SCHEMA_ENCODING),
        ("message encoding", schema.MESSAGE_ENCODING),
        ("chunk compression", schema.COMPRESSION),
        ("chunk size", f"{schema.CHUNK_SIZE_BYTES // (1024 * 1024)} MiB"),
        ("schema version", schema.SCHEMA_VERSION),
        ("map frame", schema.MAP_FRAME),
        ("robot frame", schema.BASE_FRAME),
        ("camera frame", schema.CAMERA_FRAME),
    ):
        rows.append(f"| {name} | `{value}` |")
    return "\n".join(rows) + "\n"


def cli_reference() -> str:
    """``--help`` of every command of both CLIs, as Markdown."""
    parts: list[str] = []
    for prog, group in (("rliac-data", data_main), ("rliac-eval", eval_main)):
        # the group's context, as a user's call has it (its -h / --help); fixed width:
        # help wraps to the terminal otherwise
        top = click.Context(group, info_name=prog, **group.context_settings)
        for name in sorted(group.commands):
            cmd = group.commands[name]
            ctx = click.Context(
                cmd, parent=top, info_name=name, terminal_width=80, max_content_width=80
            )
            parts.append(f"### `{prog} {name}`\n\n```\n{cmd.get_help(ctx)}\n```\n")
    return "\n".join(parts)


GENERATORS = {
    "topics": topics_table,
    "labels": labels_table,
    "metadata": metadata_table,
    "container": container_table,
    "cli": cli_reference,
}


def render(text: str) -> str:
    """``text`` with every generated block rewritten."""

    def block(m: re.Match[str]) -> str:
        return m.group(1) + GENERATORS[m.group(2)]() + m.group(4)

    return _BLOCK.sub(block, text)


def stale(paths: list[Path] | None = None) -> list[Path]:
    """Docs whose generated blocks differ from the code."""
    out = []
    for p in paths or sorted(DOCS.glob("*.md")):
        text = p.read_text(encoding="utf-8")
        if render(text) != text:
            out.append(p)
    return out


def main() -> int:
    """Rewrite the generated blocks of every docs/*.md."""
    for p in sorted(DOCS.glob("*.md")):
        text = p.read_text(encoding="utf-8")
        new = render(text)
        if new != text:
            p.write_text(new, encoding="utf-8")
            print(f"updated {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
