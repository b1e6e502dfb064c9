"""``rliac-eval isl``: learn ISL online over a dataset and write the eval frames' maps."""

from __future__ import annotations

import click

from rliac_data.cli.base import quiet_option, registry_option, skip_damaged_option
from rliac_data.errors import EvaluationError


def _checkpoints(text: str | None) -> tuple[int, ...]:
    if not text:
        return ()
    try:
        values = tuple(int(v) for v in text.split(",") if v.strip())
    except ValueError:
        msg = f"Expected --checkpoints as comma-separated frame counts (100,500), but got {text!r}"
        raise EvaluationError(msg) from None
    if any(v <= 0 for v in values):
        msg = f"Expected positive checkpoint frame counts, but got {text!r}"
        raise EvaluationError(msg)
    return values


@click.command()
@click.argument("dataset", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@click.option(
    "--out",
    "-o",
    required=True,
    type=click.Path(file_okay=False),
    help="Folder for <frame name>.png of the eval frames (names with / make subfolders).",
)
@registry_option(
    "--features",
    registry="rliac_eval.isl.features:FEATURES",
    default="make3d",
    show_default=True,
    help="Feature extractor; one that runs a network needs --weights.",
)
@click.option(
    "--weights",
    type=click.Path(exists=True, dir_okay=False),
    help="Local GoogLeNet-CAM state_dict for --features cnn (never downloaded).",
)
@click.option(
    "--variant",
    type=click.Choice(["paper", "reference"]),
    default="paper",
    show_default=True,
    help="Learner scheme: the paper's, or the authors' reference code.",
)
@click.option(
    "--order",
    type=click.Choice(["recorded", "shuffled"]),
    default="recorded",
    show_default=True,
    help="Order of the training frames.",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed.")
@click.option(
    "--checkpoints",
    metavar="N,N,...",
    help="Also write the eval maps after these numbers of training frames, to OUT/checkpoint_<n>/.",
)
@click.option(
    "--profile",
    type=click.Choice(["floor", "tabletop"]),
    default=None,
    help="Segmentation profile, for frames without a segmentation layer; default the "
    "dataset's hint, else floor (as rliac-data segment).",
)
@click.option("--save", type=click.Path(dir_okay=False), help="Save the trained model (.npz).")
@click.option(
    "--model",
    type=click.Path(exists=True, dir_okay=False),
    help="Start from a saved model; it is not trained further unless --train.",
)
@click.option(
    "--train/--no-train",
    default=None,
    help="Learn over the training frames [default: yes, or no with --model].",
)
@quiet_option
@skip_damaged_option
def isl(
    dataset: tuple[str, ...],
    out: str,
    features: str,
    weights: str | None,
    variant: str,
    order: str,
    seed: int,
    checkpoints: str | None,
    profile: str | None,
    save: str | None,
    model: str | None,
    train: bool | None,
    quiet: bool,
) -> None:
    """Learn saliency online from the depth segmentation of DATASET (ISL).

    Training frames are all frames not in the eval split; frames without a
    segmentation layer are segmented on the fly. The maps of the eval frames
    are ready for `rliac-eval saliency DATASET -m isl=OUT`.

    \b
    Example:
      rliac-eval isl office.mcap --out maps/isl/ --save isl.npz
      rliac-eval isl office.mcap office-seg.mcap -o maps/isl/ --checkpoints 100,500
      rliac-eval isl office.mcap --model isl.npz -o maps/isl-again/
    """
    from rliac_eval.isl.run import learn_and_export

    run = learn_and_export(
        list(dataset),
        out,
        features=features,
        weights=weights,
        variant=variant,
        order=order,
        seed=seed,
        checkpoints=_checkpoints(checkpoints),
        save=save,
        model=model,
        train=train,
        profile=profile,
        quiet=quiet,
    )
    line = f"{out}: {run.n_eval} eval maps after {run.n_train} training frames"
    if run.mean_error is not None:
        line += f" (mean 1-F1 vs segmentation {run.mean_error:.3f})"
    click.echo(line)
    click.echo(f"segmentation profile {run.profile} (for frames without a segmentation layer)")
    for n in run.checkpoints:
        click.echo(f"{out}/checkpoint_{n}: maps after {n} frames")
    if run.model is not None:
        click.echo(f"model saved to {run.model}")
