"""The paper's findings checked against the reproduced numbers, with tests.

Each :class:`Claim` names a finding of the paper's evaluation, the figure it
comes from, what we measured (mean ± sample std over the seeds, n) and a
verdict with three values, from a test:

- ``holds``: significant in the paper's direction after Holm's correction
  over the claims table (the table is one family);
- ``does not hold``: significant the other way;
- ``inconclusive``: neither (too few runs or frames, or a gap within the noise);
- ``not tested``: no result or no test applies (named in ``ours``).

A claim is one or several comparisons "a better than b" on one metric, each
tested as the leaderboard tests a pair (:func:`rliac_eval.leaderboard.pairwise.pair_test`):
the paired frame bootstrap for saliency and boxes (several ISL seeds against
a fixed map: every seed, intersection-union), the exact permutation test over
runs for the exploration, the exact sign-flip test over seeds for the
saliency evolution. A claim of several comparisons holds when every one
favours the paper (its p-value: the largest, intersection-union) and does
not hold when one goes against it (the smallest p of those, times the
comparisons: Bonferroni). Each claim names the test, n, its p-value before
and after Holm, and the smallest p-value the test can give at that n: a
test whose floor is above 0.05 (2 seeds) can only say ``inconclusive``.
"""

from __future__ import annotations

import html
import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rliac_eval.leaderboard import Entry, Summary
from rliac_eval.leaderboard.pairwise import FrameStore, RawTest, pair_test, run_values
from rliac_eval.leaderboard.stats import summarize
from rliac_eval.reproduce.plan import BOTTOM_UP, PAPER_STRATEGIES
from rliac_eval.stats import ALPHA, holm, sign_flip_test


@dataclass(frozen=True)
class Claim:
    """One finding.

    Attributes:
        finding: what the paper says.
        figure: the paper's figure (its LaTeX label) and panel.
        ours: what we measured.
        holds: True (holds), False (does not hold), None (inconclusive or not tested).
        test: the test behind the verdict ("" = not tested).
        n: frames, seeds or runs behind it.
        p: the claim's p-value before correction.
        p_holm: after Holm's correction over the claims table.
        p_min: the smallest p-value the test can give at this n.
        against: the tests point against the paper (the p-value is of that).
    """

    finding: str
    figure: str
    ours: str
    holds: bool | None
    test: str = ""
    n: str = ""
    p: float = math.nan
    p_holm: float = math.nan
    p_min: float = math.nan
    against: bool = False

    @property
    def verdict(self) -> str:
        """``holds``, ``does not hold``, ``inconclusive`` or ``not tested``."""
        if not self.test:
            return "not tested"
        return {True: "holds", False: "does not hold", None: "inconclusive"}[self.holds]


@dataclass(frozen=True)
class _Part:
    """One comparison of a claim: a better than b (higher: on a metric where higher is better)."""

    a: Entry | None
    b: Entry | None
    metric: str
    higher: bool


def _fmt(s: Summary | None, digits: int = 3) -> str:
    if s is None or not math.isfinite(s.mean):
        return "-"
    spread = f" ± {s.std:.{digits}f}" if s.n > 1 and math.isfinite(s.std) else ""
    return f"{s.mean:.{digits}f}{spread} (n={s.n})"


def _find(entries: Sequence[Entry], task: str, dataset: str, method: str) -> Entry | None:
    return next(
        (
            e
            for e in entries
            if e.task == task and e.method == method and e.dataset.startswith(dataset)
        ),
        None,
    )


def _metric(
    entries: Sequence[Entry], task: str, dataset: str, method: str, metric: str
) -> Summary | None:
    e = _find(entries, task, dataset, method)
    return None if e is None else e.metrics.get(metric)


def _run_summary(entry: Entry | None, metric: str) -> Summary | None:
    """``metric`` over the runs behind ``entry`` (what its test compares), or None."""
    values = [] if entry is None else run_values(entry, metric)
    return summarize(values) if values else None


def _mean(s: Summary | None) -> float:
    return s.mean if s is not None else math.nan


def _tested(claim: Claim, parts: Sequence[_Part], store: FrameStore) -> Claim:
    """``claim`` with the combined test of its comparisons (verdict set later, after Holm)."""
    tests: list[RawTest | None] = [
        None if p.a is None or p.b is None else pair_test(p.a, p.b, p.metric, store) for p in parts
    ]
    done = [(p, t) for p, t in zip(parts, tests, strict=True) if t is not None]
    if not done:
        return claim
    # a - b in the paper's direction is positive
    favour = [(t, t.difference * (1 if p.higher else -1)) for p, t in done]
    against = [t for t, d in favour if d < 0]
    names = sorted({t.test for t, _ in favour})
    ns = sorted({t.n for t, _ in favour})
    if against:
        k = len(parts)
        p = min(1.0, k * min(t.p for t in against))
        p_min = min(1.0, k * min(t.p_min for t in against))
        return replace(
            claim, test="; ".join(names), n="; ".join(ns), p=p, p_min=p_min, against=True
        )
    if len(done) < len(parts):  # a comparison without a test: the claim cannot hold
        return replace(claim, test="; ".join(names), n="; ".join(ns), p=1.0, p_min=1.0)
    return replace(
        claim,
        test="; ".join(names),
        n="; ".join(ns),
        p=max(t.p for t, _ in favour),
        p_min=max(t.p_min for t, _ in favour),
    )


def saliency_claims(entries: Sequence[Entry], store: FrameStore | None = None) -> list[Claim]:
    """ISL above the bottom-up maps on each stand-in, CAM untested, all above the segmentation."""
    store = store or FrameStore()
    out = []
    panels = {"ensta": "ENSTA", "rgbd-scenes": "RGB-D scenes", "ciptadi": "Ciptadi"}
    for name, panel in panels.items():
        isl_entry = _find(entries, "saliency", name, "isl")
        isl = None if isl_entry is None else isl_entry.metrics.get("auc")
        others = {m: _metric(entries, "saliency", name, m, "auc") for m in BOTTOM_UP}
        best = max(
            others, key=lambda m: _mean(others[m]) if math.isfinite(_mean(others[m])) else -1
        )
        seg_entry = _find(entries, "saliency", name, "segmentation")
        seg = None if seg_entry is None else seg_entry.metrics.get("auc")
        trained = " (trained on RGB-D scenes only)" if name == "ciptadi" else ""
        claim = Claim(
            f"ISL{trained} above the bottom-up maps (BMS, spectral residual, fine-grained), pooled AUC",
            f"fig:saliencyROC ({panel})",
            f"ISL {_fmt(isl)}; best bottom-up {best} {_fmt(others[best])}",
            None,
        )
        parts = [
            _Part(isl_entry, _find(entries, "saliency", name, m), "auc", True) for m in BOTTOM_UP
        ]
        out.append(_tested(claim, parts, store) if isl_entry is not None else claim)
        below = [
            m
            for m in ("isl", *BOTTOM_UP)
            if _mean(_metric(entries, "saliency", name, m, "auc")) <= _mean(seg)
        ]
        claim = Claim(
            "every map above the depth segmentation (unknown counted not salient)",
            f"fig:saliencyROC ({panel})",
            f"segmentation {_fmt(seg)}" + (f"; not above it: {', '.join(below)}" if below else ""),
            None,
        )
        parts = [
            _Part(_find(entries, "saliency", name, m), seg_entry, "auc", True)
            for m in ("isl", *BOTTOM_UP)
        ]
        out.append(_tested(claim, parts, store) if seg_entry is not None else claim)
    out.append(
        Claim(
            "ISL above the CAM maps",
            "fig:saliencyROC",
            "not run: GoogLeNet-CAM needs ImageNet weights, which cannot be had here",
            None,
        )
    )
    return out


def boxes_claims(entries: Sequence[Entry], store: FrameStore | None = None) -> list[Claim]:
    """EB+ISL above EB and EB+BMS; EB+ISL+SB the highest (area under the detection-rate curve)."""
    store = store or FrameStore()
    out = []
    sets = ("eb", "eb+bms", "eb+isl", "segboxes", "eb+isl+sb")
    for name, panel in (("rgbd-scenes", "(a) RGB-D scenes"), ("ensta", "(b) ENSTA")):
        found = {m: _find(entries, "boxes", name, m) for m in sets}
        auc = {m: None if e is None else e.metrics.get("dr_auc") for m, e in found.items()}
        dr10 = {m: _metric(entries, "boxes", name, m, "dr_10") for m in ("eb", "eb+bms", "eb+isl")}
        if auc["eb+isl"] is None:
            continue
        claim = Claim(
            "EB+ISL above EB and EB+BMS (area under detection rate vs proposals, IoU > 0.5)",
            f"fig:detectionrate {panel}",
            f"EB+ISL {_fmt(auc['eb+isl'])}, EB {_fmt(auc['eb'])}, EB+BMS {_fmt(auc['eb+bms'])}; "
            f"DR@10: {_fmt(dr10['eb+isl'])} vs {_fmt(dr10['eb'])} and {_fmt(dr10['eb+bms'])}",
            None,
        )
        parts = [_Part(found["eb+isl"], found[m], "dr_auc", True) for m in ("eb", "eb+bms")]
        out.append(_tested(claim, parts, store))
        ranked = sorted((m for m in auc if auc[m] is not None), key=lambda m: -_mean(auc[m]))
        claim = Claim(
            "EB+ISL+SB the highest detection rate",
            f"fig:detectionrate {panel}",
            "order: " + " > ".join(f"{m} {_mean(auc[m]):.3f}" for m in ranked),
            None,
        )
        parts = [
            _Part(found["eb+isl+sb"], found[m], "dr_auc", True) for m in sets if m != "eb+isl+sb"
        ]
        out.append(_tested(claim, parts, store) if found["eb+isl+sb"] is not None else claim)
    return out


def evolution_claim(points: Sequence[Sequence[tuple[int, float]]]) -> list[Claim]:
    """ISL gets better as frames are observed: AUC after the last checkpoint above the first.

    Tested over the seeds by the exact sign-flip test of (last - first):
    with n seeds it cannot go below 2 / 2^n (0.0625 for 5).
    """
    if not points:
        return []
    frames = [n for n, _ in points[0]]
    aucs = np.array([[a for _, a in run] for run in points])
    first, last = (
        Summary(float(aucs[:, 0].mean()), _std(aucs[:, 0]), len(aucs)),
        Summary(float(aucs[:, -1].mean()), _std(aucs[:, -1]), len(aucs)),
    )
    t = sign_flip_test(aucs[:, -1] - aucs[:, 0])
    return [
        Claim(
            "the saliency model improves as frames are observed (chronological order)",
            "fig:saliencyEvolution (ENSTA)",
            f"pooled AUC {_fmt(first)} after {frames[0]} frames, {_fmt(last)} after {frames[-1]}",
            None,
            test=t.test,
            n=f"{t.n_a} seeds",
            p=t.p,
            p_min=t.p_min,
            against=t.difference < 0,
        )
    ]


def _std(x: np.ndarray) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else math.nan


def exploration_claims(
    entries: Sequence[Entry], store: FrameStore | None = None, learner: str = ""
) -> list[Claim]:
    """Error order of the strategies, RL-IAC lowest, less time in corridors than random.

    ``learner`` names the exploration runs' learner after each claim's
    measured figures (``--quick`` runs a lighter forest than the paper's).
    """
    store = store or FrameStore()
    out = []
    for building, panel in (
        ("synthetic-short-corridor", "short corridor"),
        ("synthetic-long-corridor", "long corridor"),
    ):
        found = {s: _find(entries, "exploration", building, s) for s in PAPER_STRATEGIES}
        err = {s: None if e is None else e.metrics.get("auc_mean") for s, e in found.items()}
        if any(v is None for v in err.values()):
            continue
        observed = sorted(PAPER_STRATEGIES, key=lambda s: _mean(err[s]))
        ours = ", ".join(f"{s} {_fmt(err[s])}" for s in observed)
        claim = Claim(
            "RL-IAC's error the lowest over time (mean overall error over the run)",
            f"fig:RLIACExplorationStratgy ({panel})",
            ours,
            None,
        )
        parts = [_Part(found["rliac"], found[s], "auc_mean", False) for s in PAPER_STRATEGIES[1:]]
        out.append(_tested(claim, parts, store))
        claim = Claim(
            "error order RL-IAC < uniform < Schmidhuber < random",
            f"fig:RLIACExplorationStratgy ({panel})",
            "observed: " + " < ".join(observed),
            None,
        )
        chain = list(itertools.pairwise(PAPER_STRATEGIES))
        parts = [_Part(found[a], found[b], "auc_mean", False) for a, b in chain]
        out.append(_tested(claim, parts, store))
        share = {  # per run where the file keeps its runs (what the test compares)
            s: _run_summary(found[s], "share_corridor")
            or _metric(entries, "exploration", building, s, "share_corridor")
            for s in PAPER_STRATEGIES
        }
        if share["rliac"] is not None and share["random"] is not None:
            claim = Claim(
                "RL-IAC spends less time in the corridors than random exploration",
                f"fig:perCluster ({panel})",
                ", ".join(
                    f"{s} {_fmt(share[s])}" for s in PAPER_STRATEGIES if share[s] is not None
                ),
                None,
            )
            parts = [_Part(found["rliac"], found["random"], "share_corridor", False)]
            out.append(_tested(claim, parts, store))
    if learner:
        out = [replace(c, ours=f"{c.ours}; learner: {learner}") for c in out]
    return out


def with_verdicts(claims: Sequence[Claim]) -> list[Claim]:
    """The claims with Holm's correction over the table and their verdicts."""
    adjusted = holm([c.p if c.test else math.nan for c in claims])
    out = []
    for c, q in zip(claims, adjusted, strict=True):
        significant = bool(c.test) and math.isfinite(q) and q < ALPHA
        holds = None if not significant else not c.against
        out.append(replace(c, p_holm=float(q), holds=holds))
    return out


def all_claims(
    entries: Sequence[Entry],
    evolution: Sequence[Sequence[tuple[int, float]]] = (),
    *,
    explore_learner: str = "",
) -> list[Claim]:
    """Every claim, in the paper's order, tested and Holm-corrected over the table.

    ``explore_learner``: see :func:`exploration_claims`.
    """
    store = FrameStore()
    return with_verdicts(
        [
            *saliency_claims(entries, store),
            *boxes_claims(entries, store),
            *evolution_claim(evolution),
            *exploration_claims(entries, store, explore_learner),
        ]
    )


def _p(value: float) -> str:
    return f"{value:.3g}" if math.isfinite(value) else "-"


def claims_markdown(claims: Sequence[Claim]) -> str:
    """The claims as a Markdown table, with each verdict's test, n and p-values."""
    lines = [
        "| finding | paper | ours | test | n | p | p (Holm) | smallest p | verdict |",
        "|---|---|---|---|---|---:|---:|---:|---|",
    ]
    for c in claims:
        cells = [
            c.finding, c.figure, c.ours, c.test or "-", c.n or "-",
            _p(c.p), _p(c.p_holm), _p(c.p_min), c.verdict,
        ]  # fmt: skip
        lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
    tested = sum(1 for c in claims if c.test)
    lines += [
        "",
        f"Verdicts: significant at {ALPHA:g} after Holm's correction over the {tested} tested "
        "claims of this table; 'inconclusive' when neither direction is.",
    ]
    return "\n".join(lines) + "\n"


def claims_html(claims: Sequence[Claim]) -> str:
    """The claims as an HTML table (holds green, does not hold red)."""
    colour = {"holds": "#1a7f37", "does not hold": "#cf222e"}
    rows = "".join(
        f"<tr><td>{html.escape(c.finding)}</td><td>{html.escape(c.figure)}</td>"
        f"<td>{html.escape(c.ours)}</td><td>{html.escape(c.test or '-')}</td>"
        f"<td>{html.escape(c.n or '-')}</td><td>{_p(c.p)}</td><td>{_p(c.p_holm)}</td>"
        f"<td>{_p(c.p_min)}</td>"
        f"<td style='color:{colour.get(c.verdict, '#6e7781')};font-weight:600'>{c.verdict}</td></tr>"
        for c in claims
    )
    return (
        '<table class="prov"><thead><tr><th>finding</th><th>paper</th><th>ours (mean ± std, n)</th>'
        "<th>test</th><th>n</th><th>p</th><th>p (Holm)</th><th>smallest p</th>"
        f"<th>verdict</th></tr></thead><tbody>{rows}</tbody></table>"
        f"<p>Verdicts: significant at {ALPHA:g} after Holm's correction over the tested claims "
        "of this table; 'inconclusive' when neither direction is.</p>"
    )


__all__ = [
    "Claim",
    "all_claims",
    "boxes_claims",
    "claims_html",
    "claims_markdown",
    "evolution_claim",
    "exploration_claims",
    "saliency_claims",
    "with_verdicts",
]
