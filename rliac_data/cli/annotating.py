"""``rliac-data annotate`` and ``rliac-data annotations ...``: ground truth made by people."""

from __future__ import annotations

import getpass
import json
import signal

import click

from rliac_data.cli.base import RegistryChoice, RliacGroup, quiet_option

#: The annotation codecs' registry (built-ins and ``rliac.codecs`` plug-ins).
_CODECS = "rliac_data.annotations.formats:FORMATS"

_dataset_option = click.option(
    "--dataset",
    "datasets",
    multiple=True,
    required=True,
    type=click.Path(dir_okay=False),
    help="Dataset file the annotations belong to (repeat for several base files).",
)


def _who() -> str:
    try:
        return getpass.getuser()
    except (KeyError, OSError):
        return "annotator"


@click.command()
@click.argument("datasets", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option(
    "--out",
    required=True,
    type=click.Path(dir_okay=False),
    help="Annotation file (ANN.json); resumed when it exists.",
)
@click.option(
    "--select",
    "count",
    type=click.IntRange(min=1),
    default=100,
    show_default=True,
    help="Frames to select (a new file only).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the selection.")
@click.option(
    "--stratify",
    type=click.Choice(["auto", "area", "sequence", "none"]),
    default="auto",
    show_default=True,
    help="Strata the frames are drawn from in proportion (auto: area if the dataset has areas, else sequence).",
)
@click.option(
    "--min-gap-s",
    type=click.FloatRange(min=0),
    default=0.0,
    show_default=True,
    help="Least time (s) between two selected frames of one sequence.",
)
@click.option(
    "--bootstrap",
    type=click.Choice(["seg", "grabcut", "seg+grabcut", "none"]),
    default="seg+grabcut",
    show_default=True,
    help="First mask of each frame: depth segmentation, GrabCut in the dataset's boxes, both, or none.",
)
@click.option(
    "--port",
    type=click.IntRange(0, 65535),
    default=0,
    show_default=True,
    help="Port on 127.0.0.1 (0: any free port).",
)
@click.option("--no-browser", is_flag=True, help="Print the URL, do not open a browser.")
@click.option("--no-serve", is_flag=True, help="Select and bootstrap, then exit (no annotator).")
@click.option("--who", default=None, help="Annotator name for the history [default: the login].")
@quiet_option
def annotate(
    datasets: tuple[str, ...],
    out: str,
    count: int,
    seed: int,
    stratify: str,
    min_gap_s: float,
    bootstrap: str,
    port: int,
    no_browser: bool,
    no_serve: bool,
    who: str | None,
    quiet: bool,
) -> None:
    """Annotate frames of DATASETS in the browser: select, bootstrap, paint, save to OUT.

    Selects the frames (stratified, seeded; an eval split the dataset
    already has is kept), gives each a first mask (--bootstrap), and serves
    the annotator on 127.0.0.1: superpixel fill and brush (keys 1 2 3:
    salient, not salient, ignore), boxes, undo, save (S). The URL printed
    carries a token; every frame is saved to OUT as soon as it is done, and
    running the command again resumes. Give the segmentation layer after the
    dataset to bootstrap from it instead of segmenting here.

    \b
    Example:
      rliac-data annotate office.mcap --out office.ann.json --select 100 --min-gap-s 2
      rliac-data annotate office.mcap office.seg.mcap --out office.ann.json --no-browser
      rliac-data annotations commit office.ann.json --dataset office.mcap -o office.gt.mcap
    """
    import webbrowser

    from rliac_data.annotations.bootstrap import bootstrap_file
    from rliac_data.annotations.campaign import prepare, status
    from rliac_data.annotations.file import editing
    from rliac_data.annotations.server import AnnotationServer
    from rliac_data.mcap.reader import open_dataset

    with open_dataset(list(datasets)) as ds:
        ann, note = prepare(ds, out, count=count, seed=seed, stratify=stratify, min_gap_s=min_gap_s)
        click.echo(note)
        if no_serve:
            with editing(out):
                done = bootstrap_file(ann, ds, bootstrap, quiet=quiet)
            click.echo(f"{out}: {done} frames bootstrapped ({bootstrap})")
            return
        with AnnotationServer(ann, ds, port=port, mode=bootstrap, who=who or _who()) as server:
            # `kill` stops it as Ctrl-C does, also while it bootstraps: every frame is
            # saved when done, so both only close the server and release the file's lock
            signal.signal(signal.SIGTERM, signal.default_int_handler)
            try:
                done = bootstrap_file(ann, ds, bootstrap, quiet=quiet)
                if done:
                    click.echo(f"{out}: {done} frames bootstrapped ({bootstrap})")
                click.echo(f"annotator: {server.url}")
                if not no_browser:
                    webbrowser.open(server.url)
                server.serve_forever()
            except KeyboardInterrupt:
                click.echo(f"stopped; {status(ann).lines()[0]}")


@click.group(name="annotations", cls=RliacGroup)
def annotations_group() -> None:
    """Ground truth made by people: annotation files (ANN.json), the tools' formats, layers.

    \b
    Example:
      rliac-data annotations status ANN.json
      rliac-data annotations commit ANN.json --dataset office.mcap -o office.gt.mcap
    """


@annotations_group.command()
@click.argument("annotation_file", type=click.Path(dir_okay=False))
@_dataset_option
@click.option(
    "-o",
    "--output",
    required=True,
    type=click.Path(dir_okay=False),
    help="Ground-truth layer to write (.mcap).",
)
@click.option(
    "--include-bootstrapped",
    is_flag=True,
    help="Commit bootstrapped frames too (not checked by a person).",
)
@click.option("--force", is_flag=True, help="Overwrite OUTPUT if it exists.")
@quiet_option
def commit(
    annotation_file: str,
    datasets: tuple[str, ...],
    output: str,
    include_bootstrapped: bool,
    force: bool,
    quiet: bool,
) -> None:
    """Write the ground-truth layer of ANNOTATION_FILE for its dataset.

    The layer holds /ground_truth/saliency, /ground_truth/boxes (and their
    Foxglove mirrors) and /frame/area of every checked frame, the eval split
    and a provenance record; every command reads it beside the dataset.

    \b
    Example:
      rliac-data annotations commit ANN.json --dataset office.mcap -o office.gt.mcap
      rliac-eval saliency office.mcap office.gt.mcap --builtin bms --out results/
    """
    from rliac_data.annotations.commit import commit as run_commit

    summary = run_commit(
        annotation_file,
        list(datasets),
        output,
        include_bootstrapped=include_bootstrapped,
        force=force,
        quiet=quiet,
    )
    click.echo(summary.line())


@annotations_group.command(name="status")
@click.argument("annotation_file", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the status as JSON.")
def status_command(annotation_file: str, as_json: bool) -> None:
    """Where the annotation of ANNOTATION_FILE stands: statuses, areas, people, time.

    \b
    Example:
      rliac-data annotations status office.ann.json
    """
    from rliac_data.annotations.campaign import status

    report = status(annotation_file)
    if as_json:
        click.echo(json.dumps(report.as_dict(), indent=2))
    else:
        for line in report.lines():
            click.echo(line)


@annotations_group.command(name="export")
@click.argument("annotation_file", type=click.Path(dir_okay=False))
@click.argument("out", type=click.Path())
@click.option(
    "--format",
    "fmt",
    type=RegistryChoice(_CODECS),
    required=True,
    help="The tool's format (an annotation codec; some write a folder).",
)
@click.option("--force", is_flag=True, help="Replace OUT if it exists.")
def export_command(annotation_file: str, out: str, fmt: str, force: bool) -> None:
    """Write the masks and boxes of ANNOTATION_FILE in another tool's format to OUT.

    Image files are named <frame name>.png, as `rliac-data export --format png`
    writes the frames.

    \b
    Example:
      rliac-data annotations export office.ann.json --format coco office.coco.json
      rliac-data export office.mcap images/ --format png   # the images the tools open
    """
    from rliac_data.annotations.interchange import export_annotations

    written = export_annotations(annotation_file, fmt, out, force=force)
    click.echo(f"{out}: {written} frames in {fmt}")


@annotations_group.command(name="import")
@click.argument("source", type=click.Path())
@_dataset_option
@click.option(
    "--into",
    required=True,
    type=click.Path(dir_okay=False),
    help="Annotation file to add them to (created when missing).",
)
@click.option(
    "--format",
    "fmt",
    type=RegistryChoice(_CODECS, extra=("auto",)),
    default="auto",
    show_default=True,
    help="Format of SOURCE.",
)
@click.option("--force", is_flag=True, help="Replace frames that already hold another annotation.")
def import_command(
    source: str, datasets: tuple[str, ...], into: str, fmt: str, force: bool
) -> None:
    """Add the annotations of SOURCE (COCO, CVAT, LabelMe, Label Studio, PNG masks) to INTO.

    Images are matched to frames by frame name, else by image file name; a
    file of another dataset is refused, naming the first image that does
    not fit. A frame INTO already holds is replaced only with --force (the
    refusal says what would change).

    \b
    Example:
      rliac-data annotations import cvat.xml --dataset office.mcap --into office.ann.json
    """
    from rliac_data.annotations.interchange import import_annotations

    summary = import_annotations(source, list(datasets), into, format=fmt, force=force)
    click.echo(summary.line())


@annotations_group.command(name="agree")
@click.argument("first", type=click.Path(dir_okay=False))
@click.argument("second", type=click.Path(dir_okay=False))
@click.option(
    "--json", "as_json", is_flag=True, help="Print per-frame and overall figures as JSON."
)
def agree_command(first: str, second: str, as_json: bool) -> None:
    """Agreement of two annotators: salient IoU, boundary F-measure, Cohen's kappa.

    Computed per frame over the pixels neither marks ignore, and overall
    (IoU and kappa pooled over all pixels, boundary F averaged over frames).

    \b
    Example:
      rliac-data annotations agree ana.ann.json ben.ann.json
    """
    from rliac_data.annotations.agree import agree

    result = agree(first, second)
    if as_json:
        click.echo(json.dumps(result.as_dict(), indent=2))
        return
    click.echo(f"{'frame':40s} {'IoU':>6s} {'BF':>6s} {'kappa':>6s}")
    for f in result.frames:
        click.echo(f"{f.name:40s} {f.iou:6.3f} {f.boundary_f:6.3f} {f.kappa:6.3f}")
    click.echo(f"{'overall':40s} {result.iou:6.3f} {result.boundary_f:6.3f} {result.kappa:6.3f}")
    if result.only_a or result.only_b:
        click.echo(
            f"with a mask in one file only: {len(result.only_a)} in {first}, "
            f"{len(result.only_b)} in {second}"
        )


@annotations_group.command(name="truth")
@click.argument("datasets", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option(
    "--out", required=True, type=click.Path(dir_okay=False), help="Annotation file to write."
)
@click.option(
    "--like",
    type=click.Path(dir_okay=False),
    default=None,
    help="Only the frames of this annotation file (to compare with it).",
)
@click.option("--force", is_flag=True, help="Overwrite OUT if it exists.")
def truth_command(datasets: tuple[str, ...], out: str, like: str | None, force: bool) -> None:
    """Write the ground truth DATASETS already hold as an annotation file OUT.

    For agreement with a bootstrap or an annotator, or to correct that truth
    in another tool (annotations export).

    \b
    Example:
      rliac-data annotate office.mcap --out boot.json --select 50 --no-serve
      rliac-data annotations truth office.mcap --out truth.json --like boot.json
      rliac-data annotations agree boot.json truth.json
    """
    from pathlib import Path

    from rliac_data.annotations.file import AnnotationFile
    from rliac_data.annotations.truth import dataset_truth
    from rliac_data.errors import DatasetError
    from rliac_data.mcap.reader import open_dataset

    if Path(out).exists() and not force:
        msg = f"{out}: exists; pass --force to overwrite it"
        raise DatasetError(msg)
    names = None if like is None else list(AnnotationFile.load(like).frames)
    with open_dataset(list(datasets)) as ds:
        ann = dataset_truth(ds, names=names)
    ann.save(out)
    click.echo(f"{out}: the ground truth of {len(ann)} frames")
