"""Box proposals (PAPER.md section 5): generators, SCscore re-ranking, the evaluation job.

Generators (:data:`GENERATORS`: ``edgeboxes``, ``segboxes``,
``selective-search``, ``bing``) make ranked boxes per frame; a saliency map
re-ranks them with the SCscore (:class:`Reranker`, the paper's rule or the
reference code's); :func:`evaluate_boxes` scores proposal sets such as
``eb,eb+isl,segboxes,eb+isl+sb`` as detection rate against the number of
proposals and :func:`write_outputs` writes results, curves, a mosaic and a
proposals layer. See docs/boxes.md.
"""

from __future__ import annotations

from rliac_eval.boxes.cache import ProposalCache, default_cache_dir
from rliac_eval.boxes.edges import EDGE_SOURCES, EdgeDetector, EdgeSettings
from rliac_eval.boxes.generators import (
    GENERATORS,
    Bing,
    EdgeBoxes,
    ProposalGenerator,
    Proposals,
    SegBoxes,
    SelectiveSearch,
)
from rliac_eval.boxes.job import BoxesWarning, BoxRun, SetEvaluation, evaluate_boxes
from rliac_eval.boxes.outputs import summary_table, write_outputs
from rliac_eval.boxes.rerank import VARIANTS, IntegralMap, Reranker
from rliac_eval.boxes.sets import ALIASES, ProposalSet, parse_set, parse_sets

__all__ = [
    "ALIASES",
    "EDGE_SOURCES",
    "GENERATORS",
    "VARIANTS",
    "Bing",
    "BoxRun",
    "BoxesWarning",
    "EdgeBoxes",
    "EdgeDetector",
    "EdgeSettings",
    "IntegralMap",
    "ProposalCache",
    "ProposalGenerator",
    "ProposalSet",
    "Proposals",
    "Reranker",
    "SegBoxes",
    "SelectiveSearch",
    "SetEvaluation",
    "default_cache_dir",
    "evaluate_boxes",
    "parse_set",
    "parse_sets",
    "summary_table",
    "write_outputs",
]
