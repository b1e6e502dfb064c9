"""The paper's findings checked against the reproduced numbers.

Each :class:`Claim` names a finding of the paper's evaluation, the figure it
comes from, what we measured (mean ± sample std over the seeds, n) and
whether it holds. "Holds" compares means; the spread is shown so a reader
sees when a margin is within the noise of the seeds.
"""

from __future__ import annotations

import html
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from rliac_eval.leaderboard import Entry, Summary
from rliac_eval.reproduce.plan import BOTTOM_UP, PAPER_STRATEGIES


@dataclass(frozen=True)
class Claim:
    """One finding.

    Attributes:
        finding: what the paper says.
        figure: the paper's figure (its LaTeX label) and panel.
        ours: what we measured.
        holds: True / False, or None when it could not be tested.
    """

    finding: str
    figure: str
    ours: str
    holds: bool | None

    @property
    def verdict(self) -> str:
        """``holds``, ``does not hold`` or ``not tested``."""
        return {True: "holds", False: "does not hold", None: "not tested"}[self.holds]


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


def _mean(s: Summary | None) -> float:
    return s.mean if s is not None else math.nan


def saliency_claims(entries: Sequence[Entry]) -> list[Claim]:
    """ISL above the bottom-up maps on each stand-in, CAM untested, all above the segmentation."""
    out = []
    panels = {"ensta": "ENSTA", "rgbd-scenes": "RGB-D scenes", "ciptadi": "Ciptadi"}
    for name, panel in panels.items():
        isl = _metric(entries, "saliency", name, "isl", "auc")
        others = {m: _metric(entries, "saliency", name, m, "auc") for m in BOTTOM_UP}
        best = max(
            others, key=lambda m: _mean(others[m]) if math.isfinite(_mean(others[m])) else -1
        )
        seg = _metric(entries, "saliency", name, "segmentation", "auc")
        trained = " (trained on RGB-D scenes only)" if name == "ciptadi" else ""
        holds = None if isl is None else bool(_mean(isl) > max(_mean(s) for s in others.values()))
        out.append(
            Claim(
                f"ISL{trained} above the bottom-up maps (BMS, spectral residual, fine-grained), pooled AUC",
                f"fig:saliencyROC ({panel})",
                f"ISL {_fmt(isl)}; best bottom-up {best} {_fmt(others[best])}",
                holds,
            )
        )
        below = [
            m
            for m in ("isl", *BOTTOM_UP)
            if _mean(_metric(entries, "saliency", name, m, "auc")) <= _mean(seg)
        ]
        out.append(
            Claim(
                "every map above the depth segmentation (unknown counted not salient)",
                f"fig:saliencyROC ({panel})",
                f"segmentation {_fmt(seg)}"
                + (f"; not above it: {', '.join(below)}" if below else ""),
                None if seg is None else not below,
            )
        )
    out.append(
        Claim(
            "ISL above the CAM maps",
            "fig:saliencyROC",
            "not run: GoogLeNet-CAM needs ImageNet weights, which cannot be had here",
            None,
        )
    )
    return out


def boxes_claims(entries: Sequence[Entry]) -> list[Claim]:
    """EB+ISL above EB and EB+BMS; EB+ISL+SB the highest (area under the detection-rate curve)."""
    out = []
    for name, panel in (("rgbd-scenes", "(a) RGB-D scenes"), ("ensta", "(b) ENSTA")):
        auc = {
            m: _metric(entries, "boxes", name, m, "dr_auc")
            for m in ("eb", "eb+bms", "eb+isl", "segboxes", "eb+isl+sb")
        }
        dr10 = {m: _metric(entries, "boxes", name, m, "dr_10") for m in ("eb", "eb+bms", "eb+isl")}
        if auc["eb+isl"] is None:
            continue
        out.append(
            Claim(
                "EB+ISL above EB and EB+BMS (area under detection rate vs proposals, IoU > 0.5)",
                f"fig:detectionrate {panel}",
                f"EB+ISL {_fmt(auc['eb+isl'])}, EB {_fmt(auc['eb'])}, EB+BMS {_fmt(auc['eb+bms'])}; "
                f"DR@10: {_fmt(dr10['eb+isl'])} vs {_fmt(dr10['eb'])} and {_fmt(dr10['eb+bms'])}",
                bool(_mean(auc["eb+isl"]) > max(_mean(auc["eb"]), _mean(auc["eb+bms"]))),
            )
        )
        ranked = sorted((m for m in auc if auc[m] is not None), key=lambda m: -_mean(auc[m]))
        out.append(
            Claim(
                "EB+ISL+SB the highest detection rate",
                f"fig:detectionrate {panel}",
                "order: " + " > ".join(f"{m} {_mean(auc[m]):.3f}" for m in ranked),
                bool(ranked and ranked[0] == "eb+isl+sb"),
            )
        )
    return out


def evolution_claim(points: Sequence[Sequence[tuple[int, float]]]) -> list[Claim]:
    """ISL gets better as frames are observed: AUC after the last checkpoint above the first."""
    if not points:
        return []
    frames = [n for n, _ in points[0]]
    aucs = np.array([[a for _, a in run] for run in points])
    first, last = (
        Summary(float(aucs[:, 0].mean()), _std(aucs[:, 0]), len(aucs)),
        Summary(float(aucs[:, -1].mean()), _std(aucs[:, -1]), len(aucs)),
    )
    return [
        Claim(
            "the saliency model improves as frames are observed (chronological order)",
            "fig:saliencyEvolution (ENSTA)",
            f"pooled AUC {_fmt(first)} after {frames[0]} frames, {_fmt(last)} after {frames[-1]}",
            bool(last.mean > first.mean),
        )
    ]


def _std(x: np.ndarray) -> float:
    return float(x.std(ddof=1)) if len(x) > 1 else math.nan


def exploration_claims(entries: Sequence[Entry], learner: str = "") -> list[Claim]:
    """Error order of the strategies, RL-IAC lowest, less time in corridors than random.

    ``learner`` names the exploration runs' learner after each claim's
    measured figures (``--quick`` runs a lighter forest than the paper's).
    """
    out = []
    for building, panel in (
        ("synthetic-short-corridor", "short corridor"),
        ("synthetic-long-corridor", "long corridor"),
    ):
        err = {
            s: _metric(entries, "exploration", building, s, "auc_mean") for s in PAPER_STRATEGIES
        }
        if any(v is None for v in err.values()):
            continue
        observed = sorted(PAPER_STRATEGIES, key=lambda s: _mean(err[s]))
        ours = ", ".join(f"{s} {_fmt(err[s])}" for s in observed)
        out.append(
            Claim(
                "RL-IAC's error the lowest over time (mean overall error over the run)",
                f"fig:RLIACExplorationStratgy ({panel})",
                ours,
                observed[0] == "rliac",
            )
        )
        out.append(
            Claim(
                "error order RL-IAC < uniform < Schmidhuber < random",
                f"fig:RLIACExplorationStratgy ({panel})",
                "observed: " + " < ".join(observed),
                tuple(observed) == PAPER_STRATEGIES,
            )
        )
        share = {
            s: _metric(entries, "exploration", building, s, "share_corridor")
            for s in PAPER_STRATEGIES
        }
        if share["rliac"] is not None and share["random"] is not None:
            out.append(
                Claim(
                    "RL-IAC spends less time in the corridors than random exploration",
                    f"fig:perCluster ({panel})",
                    ", ".join(
                        f"{s} {_fmt(share[s])}" for s in PAPER_STRATEGIES if share[s] is not None
                    ),
                    bool(_mean(share["rliac"]) < _mean(share["random"])),
                )
            )
    if learner:
        out = [replace(c, ours=f"{c.ours}; learner: {learner}") for c in out]
    return out


def all_claims(
    entries: Sequence[Entry],
    evolution: Sequence[Sequence[tuple[int, float]]] = (),
    *,
    explore_learner: str = "",
) -> list[Claim]:
    """Every claim, in the paper's order (``explore_learner``: see :func:`exploration_claims`)."""
    return [
        *saliency_claims(entries),
        *boxes_claims(entries),
        *evolution_claim(evolution),
        *exploration_claims(entries, explore_learner),
    ]


def claims_markdown(claims: Sequence[Claim]) -> str:
    """The claims as a Markdown table."""
    lines = ["| finding | paper | ours | verdict |", "|---|---|---|---|"]
    for c in claims:
        cells = [c.finding, c.figure, c.ours, c.verdict]
        lines.append("| " + " | ".join(x.replace("|", "\\|") for x in cells) + " |")
    return "\n".join(lines) + "\n"


def claims_html(claims: Sequence[Claim]) -> str:
    """The claims as an HTML table (holds green, does not hold red)."""
    colour = {True: "#1a7f37", False: "#cf222e", None: "#6e7781"}
    rows = "".join(
        f"<tr><td>{html.escape(c.finding)}</td><td>{html.escape(c.figure)}</td>"
        f"<td>{html.escape(c.ours)}</td>"
        f"<td style='color:{colour[c.holds]};font-weight:600'>{c.verdict}</td></tr>"
        for c in claims
    )
    return (
        '<table class="prov"><thead><tr><th>finding</th><th>paper</th><th>ours (mean ± std, n)</th>'
        f"<th>verdict</th></tr></thead><tbody>{rows}</tbody></table>"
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
]
