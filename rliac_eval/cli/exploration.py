"""``rliac-eval exploration``: RL-IAC and its baselines in the semi-simulated loop."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click

from rliac_data.cli.base import (
    Size,
    jobs_option,
    params_option,
    quiet_option,
    registry_option,
    scheduler_option,
    skip_damaged_option,
)


def _strategies(
    _ctx: click.Context, _param: click.Parameter, value: tuple[str, ...]
) -> tuple[str, ...]:
    from rliac_eval.exploration.strategies import STRATEGIES

    names = tuple(n.strip() for v in value for n in v.split(",") if n.strip())
    unknown = [n for n in names if n not in STRATEGIES]
    if unknown:
        msg = f"unknown strategies {', '.join(unknown)}; known: {', '.join(STRATEGIES)}"
        raise click.BadParameter(msg)
    return names


@click.command()
@click.argument("env")
@registry_option(
    "--strategy",
    "-s",
    "strategies",
    registry="rliac_eval.exploration.strategies:STRATEGIES",
    choice=False,
    multiple=True,
    default=("rliac,uniform,schmidhuber,random",),
    show_default=True,
    callback=_strategies,
    help="Strategies (repeat or comma-separate): {names}.",
)
@click.option("--runs", default=10, show_default=True, help="Runs (seeds) per strategy.")
@click.option("--steps", default=3000, show_default=True, help="Iterations per run.")
@click.option("--out", required=True, type=click.Path(path_type=Path), help="Output folder.")
@jobs_option()
@scheduler_option()
@click.option("--seed", default=0, show_default=True, help="Base seed (run k uses seed (S, k)).")
@click.option(
    "--variant",
    type=click.Choice(["paper", "reference"]),
    default="paper",
    show_default=True,
    help="Paper parameters or the reference C++ code's.",
)
@click.option(
    "--cost-model",
    type=click.Choice(["fixed", "measured"]),
    default="fixed",
    show_default=True,
    help="Simulated clock: fixed compute times or measured ones.",
)
@click.option(
    "--log-format",
    type=click.Choice(["csv", "reference"]),
    default="csv",
    show_default=True,
    help="Per-run logs: CSV, or CSV plus the reference program's text log.",
)
@click.option(
    "--import-log",
    "import_logs",
    multiple=True,
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    help="A reference program's log to plot beside the runs (repeatable).",
)
@click.option(
    "--frames",
    type=click.IntRange(min=1),
    default=None,
    help="Frames of a generated building [default: its layout's own, the paper's sizes: "
    "short-corridor ~1050, long-corridor ~2780, office 4000 (5 Hz); at least 25 training "
    "frames a region].",
)
@click.option(
    "--size",
    type=Size(),
    default="160x120",
    show_default=True,
    help="Image size of a generated building (px).",
)
@registry_option(
    "--learner",
    registry="rliac_eval.exploration.learners:LEARNERS",
    default="isl",
    show_default=True,
    help="Pixel learner of the regions' error.",
)
@params_option(
    "--learner-param",
    "learner_params",
    help="Learner hyperparameter (JSON value; repeatable), e.g. n_trees=10 for the ISL forest.",
)
@click.option(
    "--evaluation",
    type=click.Choice(["forward", "backward"]),
    default="forward",
    show_default=True,
    help="Region error: predict the frame before training on it, or re-predict stored frames.",
)
@registry_option(
    "--features",
    registry="rliac_eval.isl.features:FEATURES",
    default="make3d",
    show_default=True,
    help="ISL feature extractor; one that runs a network needs --weights.",
)
@click.option(
    "--weights",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    default=None,
    help="Local GoogLeNet-CAM state_dict for --features cnn (never downloaded).",
)
@click.option(
    "--segmentation",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    default=None,
    help="Segmentation layer file of the dataset (else segmented here, with the profile the "
    "dataset names, else floor).",
)
@click.option(
    "--ground-truth",
    type=click.Path(exists=True, dir_okay=False, path_type=Path),
    default=None,
    help="Ground-truth layer of the dataset (rliac-data annotations commit); without any "
    "ground truth the held-out frames are scored against their depth segmentation.",
)
@click.option(
    "--holdout-seed",
    default=0,
    show_default=True,
    help="Seed of the held-out frames of a dataset without an eval split (one frame in "
    "every tenth of the recording).",
)
@click.option(
    "--build-regions",
    is_flag=True,
    help="Build regions from the map and the views even when the dataset has a region layout.",
)
@click.option(
    "--samples-per-frame", default=500, show_default=True, help="Pixels learnt per frame."
)
@click.option(
    "--max-pixels",
    default=1000,
    show_default=True,
    help="Labelled cells kept per frame in the pixel cache.",
)
@click.option("--eval-every", default=1, show_default=True, help="Overall error every N steps.")
@click.option(
    "--eval-pixels",
    default=300,
    show_default=True,
    help="Pixels per held-out frame (0 = all cached).",
)
@click.option(
    "--target-error", type=float, default=None, help="Error of the 'time to reach' column."
)
@click.option("--proto-size", default=5.0, show_default=True, help="Proto-region edge (m).")
@click.option(
    "--planner",
    type=click.Choice(["episodes", "exact", "lockstep"]),
    default="episodes",
    show_default=True,
    help="RL-IAC's planner: the paper's 1000 episodes, exact value iteration (same "
    "rewards, same gamma), or the episodes in lockstep (before issue 21; for ablations).",
)
@click.option(
    "--random-jumps/--random-edges",
    default=True,
    show_default=True,
    help="Random decisions of rliac and schmidhuber jump to a random reachable region (the "
    "reference code), or take one random edge (ablation).",
)
@click.option(
    "--score-empty-frames",
    is_flag=True,
    help="Ablation: score frames without a salient label (0 if nothing predicted, else 1) "
    "instead of the reference's rule (no error; left out of the overall error).",
)
@click.option(
    "--empty-share",
    type=click.FloatRange(0.0, 1.0),
    default=0.0,
    show_default=True,
    help="Generated buildings: this share of the rooms loses its salient objects (chosen "
    "with --seed; uninformative regions, beyond the paper).",
)
@click.option(
    "--force",
    is_flag=True,
    help="--out holds runs of another environment: delete them and run this one.",
)
@quiet_option
@skip_damaged_option
def exploration(
    env: str,
    strategies: tuple[str, ...],
    runs: int,
    steps: int,
    out: Path,
    jobs: int,
    scheduler: str | None,
    seed: int,
    variant: str,
    cost_model: str,
    log_format: str,
    import_logs: tuple[Path, ...],
    frames: int | None,
    size: tuple[int, int],
    learner: str,
    learner_params: dict[str, Any],
    evaluation: str,
    features: str,
    weights: Path | None,
    segmentation: Path | None,
    ground_truth: Path | None,
    holdout_seed: int,
    build_regions: bool,
    samples_per_frame: int,
    max_pixels: int,
    eval_every: int,
    eval_pixels: int,
    target_error: float | None,
    proto_size: float,
    planner: str,
    random_jumps: bool,
    score_empty_frames: bool,
    empty_share: float,
    force: bool,
    quiet: bool,
) -> None:
    """Run exploration strategies in the semi-simulated loop; plot error curves.

    ENV is a dataset (.mcap with poses and a grid: regions are built from the
    map and the views, or taken from its region layout) or an artificial
    building generated on the fly at its own size unless --frames says
    otherwise: short-corridor, long-corridor, office (the ENSTA-like robot
    tour). The overall
    error is measured against the ground truth (the dataset's or a
    --ground-truth layer's) or, for a recording without any, against the depth
    segmentation of held-out frames; every output says which (reference).
    Finished runs in --out are reused only when made from the same environment,
    pixel cache, learner, costs, seed and code, so a stopped experiment resumes.
    Writes runs/*.csv, error_curves.png, time_allocation.png, regions.png,
    table.md, exploration-<strategy>.json (results for rliac-eval leaderboard)
    and report/exploration_results.json.

    \b
    Example:
      rliac-eval exploration long-corridor --strategy rliac,uniform,random \\
          --runs 5 --steps 500 --out results/explore --jobs 2
      rliac-eval exploration short-corridor --frames 300 --runs 2 --steps 300 \\
          --out results/small
      rliac-eval exploration ensta.mcap --ground-truth ensta.gt.mcap --out results/ensta
    """
    from rliac_data.progress import progress
    from rliac_eval.exploration.experiment import ExperimentOptions, run_experiment
    from rliac_eval.isl.run import check_weights

    check_weights(features, None if weights is None else str(weights))

    options = ExperimentOptions(
        env=env,
        out=out,
        strategies=strategies,
        runs=runs,
        steps=steps,
        seed=seed,
        jobs=jobs,
        scheduler=scheduler,
        variant=variant,
        cost_model=cost_model,
        log_format=log_format,
        import_logs=import_logs,
        frames=frames,
        size=size,
        learner=learner,
        learner_params=learner_params,
        evaluation=evaluation,
        features=features,
        weights=weights,
        segmentation=segmentation,
        ground_truth=ground_truth,
        holdout_seed=holdout_seed,
        build_regions=build_regions,
        samples_per_frame=samples_per_frame,
        max_pixels=max_pixels,
        eval_every=eval_every,
        eval_pixels=eval_pixels,
        target_error=target_error,
        proto_size_m=proto_size,
        planner=planner,
        random_jumps=random_jumps,
        score_empty_frames=score_empty_frames,
        empty_share=empty_share,
        force=force,
        quiet=quiet,
    )
    total = len(strategies) * runs
    ticks = iter(progress(range(total), total=total, desc="runs", unit="run", quiet=quiet))

    def tick(_summary: dict[str, Any]) -> None:
        next(ticks, None)

    def stage(text: str) -> None:
        if not quiet:
            click.echo(f"[{text}]", err=True)

    def notice(text: str) -> None:
        click.echo(f"exploration: {text}", err=True)

    rep = run_experiment(options, on_stage=stage, on_run=tick, on_notice=notice)
    click.echo((out / "table.md").read_text(encoding="utf-8"), nl=False)
    click.echo(f"results: {rep.results_path}")
