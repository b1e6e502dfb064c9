"""``rliac-eval reproduce``: every figure of the paper's evaluation on the synthetic buildings.

From generation to the report: the stand-in datasets are generated and
segmented, ISL is learnt on each (one model per seed), saliency maps and box
proposals are scored, ISL's maps after a growing number of frames give the
saliency-evolution figure, the exploration strategies run on the short and
the long corridor, and the report (``report.html``) and the claims table
(``claims.md``, ``claims.json``) are written. Every part is a call of the
library behind the other commands (:mod:`rliac_eval.reproduce.parts`), runs
on :func:`rliac_data.parallel.run_tasks` (``--jobs`` / ``--scheduler``) and
is reused when everything that made it is the same
(:mod:`rliac_eval.reproduce.plan`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from rliac_data.errors import EvaluationError
from rliac_data.parallel import run_tasks
from rliac_eval.reproduce.claims import Claim, all_claims, claims_html, claims_markdown
from rliac_eval.reproduce.parts import PartTask, dataset_files, run_part
from rliac_eval.reproduce.plan import FULL, QUICK, Part, Sizes, plan

REPORT_FILE = "report.html"
CLAIMS_FILE = "claims.md"


@dataclass(frozen=True)
class ReproduceOptions:
    """What ``rliac-eval reproduce`` was asked.

    Attributes:
        out: output folder (parts, report, claims).
        quick: the small sizes (minutes) instead of the full run.
        seeds: seeds of every learnt part (ISL models, exploration runs).
        jobs: worker processes.
        scheduler: a Dask scheduler address (the workers must see ``out``).
    """

    out: Path
    quick: bool = False
    seeds: int = 5
    jobs: int = 1
    scheduler: str | None = None

    @property
    def sizes(self) -> Sizes:
        """The sizes of the parts."""
        return QUICK if self.quick else FULL


@dataclass(frozen=True)
class ReproduceSummary:
    """What a reproduction did.

    Attributes:
        report: the HTML report.
        claims: the claims, in the paper's order.
        parts: summary of every part (``reused`` says whether it was recomputed).
        wall_s: stage name -> wall time (s).
    """

    report: Path
    claims: list[Claim]
    parts: list[dict[str, Any]]
    wall_s: dict[str, float] = field(default_factory=dict)

    @property
    def reused(self) -> int:
        """Parts found finished with the same key."""
        return sum(1 for p in self.parts if p.get("reused"))


def evolution_band(aucs: Any) -> tuple[Any, Any]:
    """Mean AUC at each checkpoint over the seeds (rows of ``aucs``) and the half width of its band.

    The band is the 95 % Student's t interval of the mean over the seeds
    (:data:`rliac_eval.report.figures.BAND`), not one standard deviation;
    NaN for a single seed.
    """
    import numpy as np

    from rliac_eval.stats.seeds import t_half_width

    values = np.asarray(aucs, dtype=np.float64)
    n = values.shape[0]
    std = values.std(axis=0, ddof=1) if n > 1 else np.full(values.shape[1:], np.nan)
    return values.mean(axis=0), t_half_width(std, n)


def _evolution_section(root: Path, parts: list[dict[str, Any]]) -> tuple[str, str, str] | None:
    """The saliency-evolution figure: AUC against training frames, and one frame's maps."""
    import html

    import numpy as np

    from rliac_eval.maps import map_path, read_map_png
    from rliac_eval.plotting import pyplot
    from rliac_eval.report.figures import BAND, svg
    from rliac_eval.report.gallery import png_uri

    runs = sorted((p for p in parts if p["kind"] == "evolution"), key=lambda p: p["seed"])
    if not runs:
        return None
    frames = np.array([n for n, _ in runs[0]["points"]], dtype=float)
    aucs = np.array([[a for _, a in p["points"]] for p in runs])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.0, 3.4), dpi=100)
    mean, half = evolution_band(aucs)
    ax.plot(frames, mean, marker="o", linewidth=1.5, label=f"ISL, mean of {len(runs)} seeds")
    if len(runs) > 1:
        ax.fill_between(frames, mean - half, mean + half, alpha=0.2, linewidth=0, label=BAND)
    ax.set_xlabel("Training frames observed (chronological order)")
    ax.set_ylabel("Pooled AUC on the eval frames")
    ax.set_title("ENSTA stand-in: evolution of the saliency", fontsize=10)
    ax.grid(True, linewidth=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    fig.tight_layout()
    figure = svg(fig)
    from rliac_data.mcap.reader import open_dataset

    folders = [Path(f) for f in runs[0]["maps"]]
    with open_dataset(dataset_files(root, "ensta")) as ds:
        name = ds.eval_split[len(ds.eval_split) // 2]
        rgb = ds.read(name, ("rgb",)).need("rgb")
    tiles = [("RGB", png_uri(rgb))]
    tiles += [
        (f"after {int(n)} frames", png_uri(read_map_png(map_path(f, name))))
        for n, f in zip(frames, folders, strict=True)
    ]
    strip = "".join(
        f'<td><img src="{uri}" alt="{html.escape(t)}" data-figure="evolution" style="width:160px"><br>{html.escape(t)}</td>'
        for t, uri in tiles
    )
    body = (
        f'<figure class="fig" id="fig-evolution" data-figure="fig-evolution">{figure}'
        "<figcaption>Pooled AUC of ISL on the ENSTA stand-in's eval frames after each number "
        f"of training frames (band: {BAND})</figcaption></figure>"
        f"<p>ISL map of eval frame {html.escape(name)} as learning goes on (seed 0):</p>"
        f'<table class="gallery"><tr>{strip}</tr></table>'
    )
    return ("evolution", "Saliency evolution", body)


def reproduce(
    options: ReproduceOptions,
    *,
    on_stage: Callable[[str], None] | None = None,
    on_part: Callable[[dict[str, Any]], None] | None = None,
) -> ReproduceSummary:
    """Run (or reuse) every part, then write the report and the claims table.

    Raises:
        EvaluationError: fewer than 1 seed, or both jobs and a scheduler.
    """
    from rliac_eval.report import GalleryOptions, write_report

    if options.seeds < 1:
        msg = f"Expected --seeds >= 1, but got {options.seeds}"
        raise EvaluationError(msg)
    if options.jobs > 1 and options.scheduler:
        msg = "Give either --jobs or --scheduler, not both"
        raise EvaluationError(msg)
    stage = on_stage or (lambda _t: None)
    root = options.out
    root.mkdir(parents=True, exist_ok=True)
    waves = plan(options.sizes, options.seeds)
    done: list[dict[str, Any]] = []
    wall: dict[str, float] = {}
    for wave in ("data", "isl", "evaluation"):
        stage(f"{wave}: {len(waves[wave])} parts")
        t0 = time.perf_counter()
        tasks = [PartTask(p, str(root)) for p in waves[wave]]
        for summary in run_tasks(
            run_part, tasks, jobs=options.jobs, scheduler=options.scheduler, error=EvaluationError
        ):
            done.append(summary)
            if on_part is not None:
                on_part(summary)
        wall[wave] = time.perf_counter() - t0
    t0 = time.perf_counter()
    for part in waves["exploration"]:
        stage(f"exploration: {part.params['building']}, {options.seeds} runs per strategy")
        summary = run_part(
            PartTask(part, str(root), jobs=options.jobs, scheduler=options.scheduler)
        )
        done.append(summary)
        if on_part is not None:
            on_part(summary)
    wall["exploration"] = time.perf_counter() - t0
    stage("report")
    t0 = time.perf_counter()
    files = [f for p in done for f in p.get("results", [])]
    from rliac_eval.leaderboard import build_entries, load_all

    entries = build_entries(load_all(files))
    evolution = [
        [(int(n), float(a)) for n, a in p["points"]]
        for p in sorted((p for p in done if p["kind"] == "evolution"), key=lambda p: p["seed"])
    ]
    claims = all_claims(entries, evolution, explore_learner=options.sizes.explore_learner)
    (root / CLAIMS_FILE).write_text(claims_markdown(claims), encoding="utf-8")
    (root / "claims.json").write_text(
        json.dumps([{**asdict(c), "verdict": c.verdict} for c in claims], indent=1),
        encoding="utf-8",
    )
    sections = [("claims", "Claims of the paper", claims_html(claims))]
    evo = _evolution_section(root, done)
    if evo is not None:
        sections.append(evo)
    gallery_files = [
        *[Path(f) for f in dataset_files(root, "ensta")],
        root / "parts" / "boxes-ensta-static" / "proposals.mcap",
        root / "parts" / "boxes-ensta-isl-seed0" / "proposals.mcap",
    ]
    gallery = GalleryOptions(
        datasets=tuple(gallery_files),
        maps=(("isl", root / "parts" / "isl-ensta-seed0" / "maps"), ("bms", None)),
        boxes=("eb", "eb+isl+sb"),
        frames=3,
    )
    title = f"RL-IAC reproduced on the synthetic buildings ({'quick' if options.quick else 'full'}, {options.seeds} seeds)"
    report = write_report(
        files, root / REPORT_FILE, title=title, gallery_options=gallery, extra_sections=sections
    )
    wall["report"] = time.perf_counter() - t0
    (root / "timings.json").write_text(
        json.dumps(
            {
                "wall_s": wall,
                "parts": {
                    p["name"]: {"seconds": p.get("seconds"), "reused": p.get("reused")}
                    for p in done
                },
            },
            indent=1,
        ),
        encoding="utf-8",
    )
    return ReproduceSummary(report, claims, done, wall)


__all__ = [
    "CLAIMS_FILE",
    "REPORT_FILE",
    "Part",
    "ReproduceOptions",
    "ReproduceSummary",
    "evolution_band",
    "reproduce",
]
