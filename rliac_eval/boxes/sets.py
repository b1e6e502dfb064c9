"""Proposal sets named with ``+``: a generator, optionally a saliency map, optionally SegBoxes first.

``eb`` (EdgeBoxes as they rank), ``eb+isl`` (EdgeBoxes re-ranked by the
``isl`` map), ``segboxes`` (the segmentation's candidates), ``eb+isl+sb``
(SegBoxes kept by the ``isl`` map first, then the re-ranked EdgeBoxes),
``ss+bms`` (selective search re-ranked by BMS), ... The generator comes
first (a registered name or an alias), then at most one map, then ``sb``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rliac_data import schema
from rliac_data.errors import EvaluationError
from rliac_eval.boxes.generators import GENERATORS

#: Short names of generators in set names.
ALIASES = {"eb": "edgeboxes", "sb": "segboxes", "ss": "selective-search"}
#: The token that puts the kept SegBoxes first.
SEGBOXES_FIRST = "sb"


@dataclass(frozen=True)
class ProposalSet:
    """One proposal set to score.

    Attributes:
        name: as the user wrote it (``eb+isl+sb``), the method name of its results.
        generator: registered generator name (``edgeboxes``).
        saliency: name of the map that re-ranks it, or None.
        segboxes_first: kept SegBoxes go first (needs ``saliency``).
    """

    name: str
    generator: str
    saliency: str | None = None
    segboxes_first: bool = False

    @property
    def generators(self) -> tuple[str, ...]:
        """Generators whose proposals the set needs."""
        if self.segboxes_first:
            return (self.generator, "segboxes")
        return (self.generator,)

    @property
    def topic(self) -> str:
        """Its ``/proposals/<set>`` topic."""
        return schema.proposals_topic(self.name).name

    def describe(self) -> dict[str, object]:
        """JSON-ready description for provenance."""
        return {
            "generator": self.generator,
            "saliency": self.saliency,
            "segboxes_first": self.segboxes_first,
        }


def known_names() -> list[str]:
    """Generator names and aliases accepted as the first token."""
    return sorted({*GENERATORS.names(), *ALIASES})


def parse_set(name: str, maps: Iterable[str]) -> ProposalSet:
    """The set called ``name``, whose map (if any) must be among ``maps``.

    Raises:
        EvaluationError: an unknown generator or map (listing the known ones),
            more than one map, ``sb`` without a map or after SegBoxes.
    """
    maps = sorted(set(maps))
    tokens = [t.strip() for t in name.split("+")]
    if not name or any(not t for t in tokens):
        msg = f"Expected a proposal set like eb or eb+isl+sb, but got {name!r}"
        raise EvaluationError(msg)
    first = ALIASES.get(tokens[0], tokens[0])
    if first not in GENERATORS:
        msg = (
            f"proposal set {name}: unknown generator {tokens[0]!r}; expected one of: "
            f"{', '.join(known_names())}"
        )
        raise EvaluationError(msg)
    rest = tokens[1:]
    segboxes_first = bool(rest) and rest[-1] == SEGBOXES_FIRST
    if segboxes_first:
        rest = rest[:-1]
    if len(rest) > 1:
        msg = f"proposal set {name}: at most one saliency map re-ranks a set, but got {', '.join(rest)}"
        raise EvaluationError(msg)
    saliency = rest[0] if rest else None
    if saliency is not None and saliency not in maps:
        known = ", ".join(maps) or "none (give -m NAME=PATH or a built-in method)"
        msg = f"proposal set {name}: unknown saliency map {saliency!r}; known maps: {known}"
        raise EvaluationError(msg)
    if segboxes_first and (saliency is None or first == "segboxes"):
        msg = (
            f"proposal set {name}: '+sb' puts SegBoxes kept by a map first, so it needs a "
            "generator other than segboxes and a map, as in eb+isl+sb"
        )
        raise EvaluationError(msg)
    try:
        schema.proposals_topic(name)
    except ValueError as err:
        raise EvaluationError(f"proposal set {name}: {err}") from None
    return ProposalSet(name, first, saliency, segboxes_first)


def parse_sets(spec: str, maps: Iterable[str]) -> list[ProposalSet]:
    """Comma-separated set names, checked; their topics must differ.

    Raises:
        EvaluationError: a bad set, a set given twice, two sets on one topic.
    """
    maps = list(maps)
    names = [n.strip() for n in spec.split(",") if n.strip()]
    if not names:
        msg = "Expected --proposals with at least one set, e.g. eb,eb+isl,segboxes,eb+isl+sb"
        raise EvaluationError(msg)
    sets = [parse_set(n, maps) for n in names]
    topics: dict[str, str] = {}
    for s in sets:
        if s.topic in topics:
            what = "given twice" if topics[s.topic] == s.name else f"and {topics[s.topic]} share"
            msg = f"proposal set {s.name} {what} the topic {s.topic}"
            raise EvaluationError(msg)
        topics[s.topic] = s.name
    return sets


__all__ = [
    "ALIASES",
    "SEGBOXES_FIRST",
    "ProposalSet",
    "known_names",
    "parse_set",
    "parse_sets",
]
