"""``rliac-eval boxes``: box proposals re-ranked by saliency, as detection rate against N."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path
from typing import Any

import click

from rliac_data.cli.base import (
    jobs_option,
    quiet_option,
    registry_option,
    scheduler_option,
    skip_damaged_option,
)
from rliac_eval.boxes.edges import EDGE_SOURCES, EdgeSettings
from rliac_eval.boxes.generators import EdgeBoxes, SelectiveSearch

_EB = {f.name: f.default for f in dataclasses.fields(EdgeBoxes) if f.name != "edges"}
_EDGES = {f.name: f.default for f in dataclasses.fields(EdgeSettings)}
_SS = {f.name: f.default for f in dataclasses.fields(SelectiveSearch)}


def _float(name: str, help: str, defaults: dict[str, Any] = _EB) -> Any:
    return click.option(
        "--" + name.replace("_", "-"),
        name,
        type=float,
        default=defaults[name],
        show_default=True,
        help=help,
    )


def _int(name: str, help: str, defaults: dict[str, Any] = _EDGES) -> Any:
    return click.option(
        "--" + name.replace("_", "-"),
        name,
        type=click.IntRange(min=0),
        default=defaults[name],
        show_default=True,
        help=help,
    )


@click.command()
@click.argument("dataset", nargs=-1, required=True, type=click.Path(exists=True, dir_okay=False))
@registry_option(
    "--proposals",
    "-p",
    "sets",
    registry="rliac_eval.boxes.generators:GENERATORS",
    choice=False,
    required=True,
    metavar="SETS",
    help="Comma-separated proposal sets: a generator ({names}; eb, sb, ss for short), "
    "then a map that re-ranks it, then 'sb' to put the SegBoxes it keeps first: "
    "eb,eb+isl,eb+bms,segboxes,eb+isl+sb.",
)
@registry_option(
    "--method",
    "-m",
    "methods",
    registry="rliac_eval.methods:ready_methods",
    choice=False,
    multiple=True,
    metavar="NAME=PATH",
    help="A map named in the sets: a folder of <frame name>.png, a layer .mcap with "
    "/saliency/NAME, or NAME for a /saliency/NAME topic of DATASET. Methods that need "
    "no parameter ({names}) need none. Repeatable.",
)
@click.option(
    "--split",
    type=click.Choice(["eval", "all"]),
    default="eval",
    show_default=True,
    help="Frames scored: the eval split, or every frame with ground-truth boxes.",
)
@click.option("--allow-missing", is_flag=True, help="Score sets whose map lacks some frames.")
@click.option(
    "--variant",
    type=click.Choice(["paper", "reference"]),
    default="paper",
    show_default=True,
    help="SCscore rule: the paper's mean saliency, or the reference code's (central third, "
    "blur, SegBoxes >= 5000 px^2, near-duplicates suppressed).",
)
@click.option(
    "--candidates",
    type=click.IntRange(min=1),
    default=100,
    show_default=True,
    help="Proposals each generator makes a frame; re-ranking orders the best N "
    "(100 as in the paper; more is an extension).",
)
@click.option(
    "--max-proposals",
    type=click.IntRange(min=100),
    default=100,
    show_default=True,
    help="Largest number of proposals N on the curve (the paper's stops at 100).",
)
@_float("alpha", "EdgeBoxes: step of the sliding-window search (IoU of neighbouring boxes).")
@_float("beta", "EdgeBoxes: NMS threshold between boxes (paper 0.7; OpenCV's default 0.75).")
@_float("eta", "EdgeBoxes: adaptation rate of the NMS threshold.")
@_float("min_score", "EdgeBoxes: smallest edge score h kept.")
@_float("edge_min_mag", "EdgeBoxes: edges weaker than this are dropped.")
@_float("edge_merge_thr", "EdgeBoxes: orientation tolerance when grouping edges.")
@_float("cluster_min_mag", "EdgeBoxes: edge groups weaker than this are dropped.")
@_float("max_aspect_ratio", "EdgeBoxes: largest box aspect ratio.")
@_float("min_box_area", "EdgeBoxes: smallest box area (px^2; meant for 640x480).")
@_float("gamma", "EdgeBoxes: affinity sensitivity.")
@_float("kappa", "EdgeBoxes: scale sensitivity.")
@click.option(
    "--edges",
    "edge_source",
    type=click.Choice(EDGE_SOURCES),
    default=_EDGES["source"],
    show_default=True,
    help="Edge map of EdgeBoxes: Dollar's gradient fallback, its max with relative depth "
    "jumps (rgbd), Canny, or the structured-edge forest (sed, needs --sed-model).",
)
@click.option(
    "--sed-model",
    type=click.Path(exists=True, dir_okay=False),
    help="Structured-edge forest (model.yml.gz) for --edges sed (not shipped: non-commercial licence).",
)
@_int("smoothing_radius", "Triangle filter radius of the gradient (px).")
@_int("orientation_radius", "Triangle filter radius of the edge orientation (px).")
@_int("nms_radius", "Edge NMS radius (px).")
@_int("boundary_radius", "Edge NMS suppression at the image boundary (px).")
@_float("nms_multiplier", "Edge NMS conservative multiplier.", _EDGES)
@_float("depth_jump", "rgbd: relative depth change per px that makes a full edge.", _EDGES)
@_float("canny_low", "canny: low hysteresis threshold (grey levels).", _EDGES)
@_float("canny_high", "canny: high hysteresis threshold (grey levels).", _EDGES)
@click.option(
    "--ss-scale",
    type=float,
    default=_SS["scale"],
    show_default=True,
    help="selective-search: image scale before the search.",
)
@click.option(
    "--ss-mode",
    type=click.Choice(["fast", "quality"]),
    default=_SS["mode"],
    show_default=True,
    help="selective-search: OpenCV strategy.",
)
@click.option(
    "--bing-model",
    type=click.Path(exists=True, file_okay=False),
    help="bing: folder of a trained BING model (ObjNessB2W8MAXBGR.*.yml.gz).",
)
@click.option(
    "--cache",
    "cache_dir",
    type=click.Path(file_okay=False),
    help="Proposal cache folder [default: $XDG_CACHE_HOME/rliac/proposals].",
)
@click.option("--no-cache", is_flag=True, help="Compute every proposal; read and write no cache.")
@click.option(
    "--mosaic-frames",
    type=click.IntRange(min=0),
    default=4,
    show_default=True,
    help="Sample frames in mosaic.png (0: no mosaic).",
)
@click.option("--no-layer", is_flag=True, help="Do not write the proposals.mcap layer.")
@jobs_option("Worker processes reading frames and making proposals.")
@scheduler_option()
@click.option(
    "--out",
    "-o",
    required=True,
    type=click.Path(file_okay=False),
    help="Folder for the results JSON per set, detection_rate.csv/.png, mosaic.png, proposals.mcap.",
)
@click.option("--json", "as_json", is_flag=True, help="Print the table as JSON records.")
@quiet_option
@skip_damaged_option
def boxes(
    dataset: tuple[str, ...],
    sets: str,
    methods: tuple[str, ...],
    split: str,
    allow_missing: bool,
    variant: str,
    candidates: int,
    max_proposals: int,
    edge_source: str,
    sed_model: str | None,
    ss_scale: float,
    ss_mode: str,
    bing_model: str | None,
    cache_dir: str | None,
    no_cache: bool,
    mosaic_frames: int,
    no_layer: bool,
    jobs: int,
    scheduler: str | None,
    out: str,
    as_json: bool,
    quiet: bool,
    **params: Any,
) -> None:
    """Score box proposals on DATASET (base file + layers: segmentation, ground truth).

    Prints, per set: detection rate (a ground-truth box is detected when a
    proposal overlaps it with IoU > 0.5) at 10 and 100 proposals, the area
    under the detection-rate curve, recall at IoU 0.7, average recall over
    IoU 0.5-1, mean proposals a frame, frames used and missing. Ground truth
    is /ground_truth/boxes of the base file or of a ground-truth layer.

    \b
    Example:
      rliac-eval boxes office.mcap office.seg.mcap -m isl=maps/isl \\
          --proposals eb,eb+isl,eb+bms,segboxes,eb+isl+sb -o results/boxes
      rliac-eval boxes office.mcap office.seg.mcap -m isl=maps/isl \\
          --proposals eb+isl+sb --candidates 1000 --variant reference -o results/ref
    """
    from rliac_eval.boxes import default_cache_dir, evaluate_boxes, summary_table, write_outputs
    from rliac_eval.maps import parse_method_spec

    edges = {k: params.pop(k) for k in list(params) if k in _EDGES}
    edges.update(source=edge_source, sed_model=sed_model)
    generator_params: dict[str, dict[str, Any]] = {
        "edgeboxes": {**params, "edges": EdgeSettings(**edges)},
        "selective-search": {"scale": ss_scale, "mode": ss_mode},
        "bing": {"model": bing_model or ""},
    }
    cache = None if no_cache else Path(cache_dir) if cache_dir else default_cache_dir()
    sources = [parse_method_spec(spec) for spec in methods]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = evaluate_boxes(
            list(dataset),
            sets,
            sources,
            split=split,
            allow_missing=allow_missing,
            variant=variant,
            candidates=candidates,
            max_proposals=max_proposals,
            generator_params=generator_params,
            cache_dir=cache,
            keep=0 if no_layer and mosaic_frames == 0 else max_proposals,
            jobs=jobs,
            scheduler=scheduler,
            quiet=quiet,
        )
    for w in caught:
        click.echo(f"warning: {w.message}", err=True)
    write_outputs(run, Path(out), mosaic_frames=mosaic_frames, layer=not no_layer)
    table = summary_table(run)
    if as_json:
        click.echo(table.to_json(orient="records", indent=1))
        return
    click.echo(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    made = ", ".join(f"{g} {n}" for g, n in sorted(run.generated.items())) or "none"
    read = ", ".join(f"{g} {n}" for g, n in sorted(run.cached.items())) or "none"
    click.echo(f"proposals computed: {made}; read from the cache: {read}")
    click.echo(
        f"results: {out}/ (one JSON per set, detection_rate.csv/.png, mosaic.png, proposals.mcap)"
    )
