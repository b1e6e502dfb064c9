"""``rliac-eval reproduce``: the paper's evaluation on the synthetic buildings, end to end."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from rliac_data.cli.base import jobs_option, quiet_option, scheduler_option


def size_notes(sizes: Any, *, quick: bool) -> list[str]:
    """What the run's sizes are: small ones said to be small, long generations announced.

    Args:
        sizes: the run's :class:`~rliac_eval.reproduce.plan.Sizes`.
        quick: whether these are ``--quick``'s.
    """
    from rliac_data.cli.synth import announcement
    from rliac_data.synth import generate
    from rliac_eval.reproduce.plan import STAND_INS

    explore = {
        b: generate(b, frames=sizes.explore_frames, size=sizes.explore_size).frame_count
        for b in ("short-corridor", "long-corridor")
    }
    if quick:
        stand_ins = ", ".join(f"{s.name} {sizes.frames[s.name]}" for s in STAND_INS)
        corridors = ", ".join(f"{b} {n}" for b, n in explore.items())
        return [
            f"--quick: small sizes, not the paper's (frames: {stand_ins}; exploration "
            f"{corridors}, {sizes.explore_steps} steps); the full run uses the paper's"
        ]
    notes, hint = [], "--quick is minutes"
    for s in STAND_INS:
        text = announcement("mcap", sizes.frames[s.name], sizes.size, hint=hint)
        if text:
            notes.append(f"{s.name} ({s.building}): {text}")
    for b, n in explore.items():
        text = announcement("mcap", n, sizes.explore_size, with_pixel_cache=True, hint=hint)
        if text:
            notes.append(f"exploration {b}: {text}")
    return notes


@click.command()
@click.option(
    "--out", required=True, type=click.Path(file_okay=False, path_type=Path), help="Output folder."
)
@click.option("--quick", is_flag=True, help="Small sizes (minutes) instead of the full run.")
@click.option(
    "--seeds",
    default=5,
    show_default=True,
    help="Seeds of ISL and runs of each exploration strategy.",
)
@jobs_option()
@scheduler_option()
@quiet_option
def reproduce(
    out: Path, quick: bool, seeds: int, jobs: int, scheduler: str | None, quiet: bool
) -> None:
    """Regenerate every figure of the paper's evaluation on the synthetic buildings.

    Generates the stand-ins of ENSTA, RGB-D scenes and Ciptadi, segments them,
    learns ISL (one model per seed; Ciptadi's comes from RGB-D scenes), scores
    saliency (ROC), box proposals (detection rate) and the saliency
    evolution, runs the exploration strategies on the short and the long
    corridor, then writes OUT/report.html and the claims table (OUT/claims.md:
    each finding of the paper, its figure, ours with its spread, the test
    with n and its p-values, and a verdict: holds, does not hold or
    inconclusive, after Holm's correction over the table). Finished parts
    whose inputs are unchanged are reused, so a stopped run resumes. The
    exploration runs learn with the paper's ISL forest (50 trees, 4 retrained
    on 70 % an update, 100,000 samples, 500 pixels a frame); --quick with a
    light one (10 trees, 1 retrained, 5,000 samples, 100 pixels), named in
    the claims table.

    \b
    Example:
      rliac-eval reproduce --out repro --quick --seeds 2 --jobs 2
      rliac-eval reproduce --out repro --seeds 5 --scheduler tcp://host:8786
    """
    import time

    from rliac_data.progress import progress
    from rliac_eval.reproduce import CLAIMS_FILE, ReproduceOptions
    from rliac_eval.reproduce import reproduce as run
    from rliac_eval.reproduce.claims import claims_markdown
    from rliac_eval.reproduce.plan import plan

    options = ReproduceOptions(out=out, quick=quick, seeds=seeds, jobs=jobs, scheduler=scheduler)
    total = sum(len(v) for v in plan(options.sizes, seeds).values())
    ticks = iter(progress(range(total), total=total, desc="parts", unit="part", quiet=quiet))

    def tick(_summary: dict[str, Any]) -> None:
        next(ticks, None)

    def stage(text: str) -> None:
        if not quiet:
            click.echo(f"[{text}]", err=True)

    for line in size_notes(options.sizes, quick=quick):
        click.echo(f"reproduce: {line}", err=True)
    t0 = time.perf_counter()
    summary = run(options, on_stage=stage, on_part=tick)
    click.echo(claims_markdown(summary.claims), nl=False)
    verdicts = [c.verdict for c in summary.claims]
    counts = ", ".join(
        f"{verdicts.count(v)} {v}"
        for v in ("holds", "does not hold", "inconclusive", "not tested")
        if v in verdicts
    )
    click.echo(
        f"claims: {counts}; {summary.reused} of {len(summary.parts)} parts reused; "
        f"{time.perf_counter() - t0:.0f} s"
    )
    click.echo(f"claims: {out / CLAIMS_FILE}")
    click.echo(f"report: {summary.report}")
