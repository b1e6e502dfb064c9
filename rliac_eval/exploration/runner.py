"""Many runs of the loop, in parallel, resumable, summarised in curves and tables.

The environment and its pixel cache are written once to the output folder
(``environment.pkl``, ``pixels.npz``); each run reads them, simulates, and
writes ``runs/<strategy>-run<k>.csv`` (plus ``.log`` in the reference format
on request) and, last, ``runs/<strategy>-run<k>.json``, its summary. A run
whose summary exists with the same parameters (the environment's
fingerprint, the pixel cache's key, the learner, the costs, the seed, the
loop's settings and the code that computes a run, :func:`run_code_fingerprint`)
is finished and skipped, so an interrupted experiment
resumes where it stopped; any other run is computed again. An output folder
holding runs of another environment is refused (:func:`claim_output`)
unless forced, which deletes them.

Runs go to a process pool (``concurrent.futures``, ``jobs`` workers) or to a
Dask cluster (``scheduler``: an address such as ``tcp://host:8786``; the
workers must see the output folder, e.g. on a shared file system).
"""

from __future__ import annotations

import functools
import json
import math
import os
import pickle
import platform
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.errors import EvaluationError
from rliac_data.files import atomic_path, atomic_write_text
from rliac_data.parallel import run_tasks
from rliac_eval import __version__
from rliac_eval.exploration.compare import comparison_markdown
from rliac_eval.exploration.curves import (
    Curve,
    area_share,
    error_curves,
    format_table,
    lead,
    summary_table,
)
from rliac_eval.exploration.environment import Environment
from rliac_eval.exploration.learners import LearnerSpec
from rliac_eval.exploration.logs import read_csv, write_csv, write_reference_log
from rliac_eval.exploration.pixels import PixelCache
from rliac_eval.exploration.render import plot_error_curves, plot_time_allocation, render_regions
from rliac_eval.exploration.simulator import CostModel, SimulationConfig, StepRecord, simulate
from rliac_eval.exploration.strategies import STRATEGIES
from rliac_eval.results import Provenance, Results, TaskSpec, register_task
from rliac_eval.stats.seeds import mean_interval

ENV_FILE = "environment.pkl"
PIXELS_FILE = "pixels.npz"
RUNS_DIR = "runs"
#: The experiment's own summary, in a sub-folder so that ``<out>/*.json`` holds only
#: shared-schema results files (what ``rliac-eval leaderboard`` reads).
RESULTS_FILE = "report/exploration_results.json"
#: How each reference reads in a label.
REFERENCE_WORDS = {"ground-truth": "ground truth", "segmentation": "depth segmentation"}

register_task(
    "exploration",
    TaskSpec(
        main_metric="auc_mean",
        higher_is_better=False,
        columns=(
            "auc_mean",
            "auc_std",
            "final_error",
            "time_to_target_s",
            "share_corridor",
            "runs",
        ),
    ),
)


#: The modules whose code decides a run's step records: the loop, the
#: strategies, planners and meta-learner, the learners and the forest, the
#: environment's and pixel cache's methods, the error score, and the region
#: and grid code whose constants (the robot's speed) the moves are costed with.
RUN_CODE_MODULES = (
    "rliac_data.grid",
    "rliac_data.regions",
    "rliac_eval.exploration._planning",
    "rliac_eval.exploration.environment",
    "rliac_eval.exploration.learners",
    "rliac_eval.exploration.metalearner",
    "rliac_eval.exploration.navigation",
    "rliac_eval.exploration.pixels",
    "rliac_eval.exploration.simulator",
    "rliac_eval.exploration.strategies",
    "rliac_eval.isl._kernels",
    "rliac_eval.isl.forest",
    "rliac_eval.isl.learner",
    "rliac_eval.metrics.f1",
)
#: The numerical libraries a run computes with (their versions are part of its code).
RUN_LIBRARIES = ("numpy", "scipy", "sklearn", "numba", "networkx", "cv2")


@functools.cache
def run_code_fingerprint() -> str:
    """sha256 (hex) of the source of :data:`RUN_CODE_MODULES` and the versions of :data:`RUN_LIBRARIES`.

    Part of every run's parameters (:meth:`RunSpec.as_dict`): a finished run
    is reused only by the code that made it, so an edited loop, strategy or
    learner computes its runs again instead of reading stale ones.
    """
    import hashlib
    import importlib

    from rliac_data.files import code_hash

    versions = " ".join(
        f"{name} {importlib.import_module(name).__version__}" for name in RUN_LIBRARIES
    )
    text = f"{code_hash(*RUN_CODE_MODULES)} {versions}"
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class RunSpec:
    """One run: a simulation config, a learner, and how to log it.

    Attributes:
        config: the loop's parameters (strategy, seed, steps, ...).
        run: index of the run among the strategy's runs.
        learner: the learner.
        costs: the cost model.
        log_format: ``csv`` or ``reference``.
        environment: fingerprint of the environment (:attr:`Environment.fingerprint`).
        pixels: key of the pixel cache (:attr:`PixelCache.key`).
    """

    config: SimulationConfig
    run: int
    learner: LearnerSpec = field(default_factory=LearnerSpec)
    costs: CostModel = field(default_factory=CostModel)
    log_format: str = "csv"
    environment: str = ""
    pixels: str = ""

    @property
    def key(self) -> str:
        """File stem of the run's logs."""
        return f"{self.config.strategy}-run{self.run:02d}"

    def as_dict(self) -> dict[str, Any]:
        """JSON-able parameters (what must match for a finished run to be reused)."""
        return {
            "config": asdict(self.config),
            "run": self.run,
            "learner": {"name": self.learner.name, "params": dict(self.learner.params)},
            "costs": asdict(self.costs),
            "environment": self.environment,
            "pixels": self.pixels,
            "code": run_code_fingerprint(),
        }


def run_seed(base_seed: int, run: int) -> int:
    """Seed of run ``run``: the same for every strategy (common random numbers)."""
    return int(np.random.SeedSequence([base_seed, run]).generate_state(1)[0])


def make_specs(
    strategies: Sequence[str],
    *,
    runs: int,
    seed: int = 0,
    learner: LearnerSpec | None = None,
    costs: CostModel | None = None,
    log_format: str = "csv",
    environment: str = "",
    pixels: str = "",
    **config: Any,
) -> list[RunSpec]:
    """The runs of an experiment: ``runs`` seeds for each strategy.

    ``environment`` and ``pixels`` (the environment's fingerprint and the pixel
    cache's key) belong to every run's parameters, so a run is reused only
    on the same inputs.
    """
    unknown = [s for s in strategies if s not in STRATEGIES]
    if unknown:
        msg = f"Unknown strategies {unknown}; expected some of {', '.join(STRATEGIES)}"
        raise EvaluationError(msg)
    if log_format not in ("csv", "reference"):
        msg = f"Expected log format 'csv' or 'reference', but got {log_format!r}"
        raise EvaluationError(msg)
    return [
        RunSpec(
            SimulationConfig(strategy=s, seed=run_seed(seed, k), **config),
            k,
            learner or LearnerSpec(),
            costs or CostModel(),
            log_format,
            environment,
            pixels,
        )
        for s in strategies
        for k in range(runs)
    ]


_LOADED: dict[str, tuple[float, Any]] = {}


def _load(path: Path, loader: Callable[[Path], Any]) -> Any:
    """Load once per process (reloaded when the file changes)."""
    mtime = path.stat().st_mtime
    cached = _LOADED.get(str(path))
    if cached is None or cached[0] != mtime:
        _LOADED[str(path)] = (mtime, loader(path))
    return _LOADED[str(path)][1]


def _load_env(path: Path) -> Environment:
    with path.open("rb") as fh:
        env = pickle.load(fh)
    if not isinstance(env, Environment):
        msg = f"{path}: not a pickled Environment"
        raise EvaluationError(msg)
    return env


def _summary_path(out_dir: Path, spec: RunSpec) -> Path:
    return out_dir / RUNS_DIR / f"{spec.key}.json"


def is_finished(out_dir: Path, spec: RunSpec) -> bool:
    """True when the run's summary and log exist with the same parameters."""
    path = _summary_path(out_dir, spec)
    if not path.exists() or not (out_dir / RUNS_DIR / f"{spec.key}.csv").exists():
        return False
    try:
        stored = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return False
    return bool(stored.get("spec") == json.loads(json.dumps(spec.as_dict())))


def warm_up(out_dir: str) -> None:
    """Load the environment and pixel cache of ``out_dir`` into this process (worker start-up)."""
    out = Path(out_dir)
    _load(out / ENV_FILE, _load_env)
    _load(out / PIXELS_FILE, PixelCache.load)


def run_one(spec: RunSpec, out_dir: str) -> dict[str, Any]:
    """Simulate one run from the files of ``out_dir`` and write its logs (worker entry point)."""
    out = Path(out_dir)
    if is_finished(out, spec):
        return dict(json.loads(_summary_path(out, spec).read_text(encoding="utf-8")))
    env = _load(out / ENV_FILE, _load_env)
    pixels = _load(out / PIXELS_FILE, PixelCache.load)
    learner = spec.learner.build(spec.config.seed)
    result = simulate(env, pixels, learner, spec.config, costs=spec.costs)
    runs = out / RUNS_DIR
    runs.mkdir(parents=True, exist_ok=True)
    write_csv(runs / f"{spec.key}.csv", result.records)
    if spec.log_format == "reference":
        write_reference_log(runs / f"{spec.key}.log", result.records, result.region_scores)
    summary = {"key": spec.key, "spec": spec.as_dict(), **result.summary()}
    atomic_write_text(_summary_path(out, spec), json.dumps(summary, indent=1))
    return summary


def claim_output(out_dir: Path, env: Environment, *, force: bool = False) -> None:
    """Make ``out_dir`` the folder of ``env``'s runs, refusing to mix environments.

    Finished runs of another environment (another fingerprint: other
    frames, resolution, regions, split or source) would sit beside the new
    ones, and the reports would mix them: without ``force`` that is an
    error (nothing is touched); with it, those runs and the results files
    built on them are deleted.

    Raises:
        EvaluationError: ``out_dir`` holds runs of another environment and
            ``force`` is False.
    """
    fingerprint = env.fingerprint
    stale: list[Path] = []
    for path in sorted((out_dir / RUNS_DIR).glob("*.json")):
        try:
            spec = json.loads(path.read_text(encoding="utf-8")).get("spec", {})
        except (OSError, json.JSONDecodeError, AttributeError):
            spec = {}
        if spec.get("environment") != fingerprint:
            stale.append(path)
    if not stale:
        return
    if not force:
        msg = (
            f"{out_dir}: holds {len(stale)} runs of another environment (e.g. "
            f"{stale[0].stem}; this one is {env.name}, {fingerprint[:12]}); pass --force "
            "to delete them and run this one, or choose another --out"
        )
        raise EvaluationError(msg)
    for path in stale:
        for other in path.parent.glob(f"{path.stem}.*"):
            other.unlink()
    for path in [*out_dir.glob("exploration-*.json"), out_dir / RESULTS_FILE]:
        path.unlink(missing_ok=True)


def prepare_output(out_dir: Path, env: Environment, pixels: PixelCache | None = None) -> None:
    """Write the environment (if changed) and the pixel cache (if given) the runs read."""
    out_dir.mkdir(parents=True, exist_ok=True)
    env_path = out_dir / ENV_FILE
    fingerprint = env.fingerprint
    stamp = out_dir / "environment.sha256"
    if not (env_path.exists() and stamp.exists() and stamp.read_text() == fingerprint):
        with atomic_path(env_path) as tmp, tmp.open("wb") as fh:
            pickle.dump(env, fh)
        atomic_write_text(stamp, fingerprint)
    if pixels is not None:
        pixels.save(out_dir / PIXELS_FILE)


def execute(
    specs: Sequence[RunSpec],
    out_dir: Path,
    *,
    jobs: int = 1,
    scheduler: str | Any | None = None,
    on_done: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Run the unfinished ``specs`` (serially, on a process pool or on Dask); return all summaries.

    Args:
        specs: the runs.
        out_dir: folder prepared by :func:`prepare_output`.
        jobs: worker processes (1 = in this process).
        scheduler: a Dask scheduler address or a ``distributed.Client``.
        on_done: called with each finished run's summary.
    """
    out = str(out_dir)
    pending = [s for s in specs if not is_finished(out_dir, s)]
    done: dict[str, dict[str, Any]] = {}

    def finished(summary: dict[str, Any]) -> None:
        done[summary["key"]] = summary
        if on_done is not None:
            on_done(summary)

    work = functools.partial(run_one, out_dir=out)
    for summary in run_tasks(work, pending, jobs=jobs, scheduler=scheduler, error=EvaluationError):
        finished(summary)
    summaries = []
    for s in specs:
        if s.key not in done:
            done[s.key] = json.loads(_summary_path(out_dir, s).read_text(encoding="utf-8"))
        summaries.append(done[s.key])
    return summaries


def load_runs(out_dir: Path, specs: Iterable[RunSpec]) -> dict[str, list[tuple[StepRecord, ...]]]:
    """Records of every run, grouped by strategy (in spec order)."""
    runs: dict[str, list[tuple[StepRecord, ...]]] = {}
    for s in specs:
        runs.setdefault(s.config.strategy, []).append(read_csv(out_dir / RUNS_DIR / f"{s.key}.csv"))
    return runs


@dataclass(frozen=True, eq=False)
class ExperimentReport:
    """What :func:`report` produced."""

    curves: dict[str, Curve]
    table: list[dict[str, float | str | int]]
    results_path: Path


#: What the benchmark must show to tell strategies apart (issue 21 item 4): uniform's error
#: on the room frames falls by at least this much between step 1000 and step 3000.
ROOM_FALL_EXPECTED = 0.05


def discrimination(
    summaries: Sequence[Mapping[str, Any]], table: Sequence[Mapping[str, Any]]
) -> str:
    """One line: can this benchmark discriminate? (issue 21 item 4; says so when it fails).

    How much uniform's mean error on the held-out room frames falls between
    step 1000 and step 3000 (expected at least :data:`ROOM_FALL_EXPECTED`),
    and the gap between the best and the worst exploring strategy's area
    under the error curve in standard errors (sqrt(se_best^2 + se_worst^2),
    se = auc_std / sqrt(runs - 1), auc_std being over the runs with ddof 0).
    """
    falls = []
    for s in summaries:
        room = s.get("room_error") or {}
        if s.get("config", {}).get("strategy") == "uniform" and "1000" in room and "3000" in room:
            falls.append(float(room["1000"]) - float(room["3000"]))
    falls = [f for f in falls if math.isfinite(f)]
    if falls:
        fall = float(np.mean(falls))
        verdict = "holds" if fall >= ROOM_FALL_EXPECTED else "FAILS: little left to learn"
        room_part = (
            f"uniform's room-frame error falls {fall:.3f} from step 1000 to 3000 "
            f"(n={len(falls)}; expected >= {ROOM_FALL_EXPECTED}: {verdict})"
        )
    else:
        room_part = "uniform's room-frame fall from step 1000 to 3000 not measured (no uniform run evaluated at both)"
    rows = [
        r for r in table
        if r.get("strategy") in STRATEGIES and not STRATEGIES.get(str(r["strategy"])).offline
        and isinstance(r.get("runs"), int) and math.isfinite(float(r.get("auc_mean", math.nan)))
    ]  # fmt: skip
    if len(rows) >= 2:
        best = min(rows, key=lambda r: float(r["auc_mean"]))
        worst = max(rows, key=lambda r: float(r["auc_mean"]))
        se = math.sqrt(
            sum(float(r["auc_std"]) ** 2 / max(int(r["runs"]) - 1, 1) for r in (best, worst))
        )
        gap = float(worst["auc_mean"]) - float(best["auc_mean"])
        sigmas = f"{gap / se:.1f}" if se > 0 and math.isfinite(se) else "-"
        gap_part = (
            f"best - worst area gap {gap:.4f} = {sigmas} standard errors "
            f"({best['strategy']} against {worst['strategy']})"
        )
    else:
        gap_part = "best - worst gap not measured (fewer than two exploring strategies)"
    return f"discrimination: {room_part}; {gap_part}"


#: The steps whose overall errors the memory check compares (issue 21 item 3): a learner
#: that keeps what it learnt ends a 3000-step run no worse than it was at step 300.
MEMORY_STEPS = (300, 3000)


def memory_check(runs: Mapping[str, Sequence[Sequence[StepRecord]]]) -> str:
    """One line: does the learner keep what it learnt? (issue 21 item 3; says so when it fails).

    For every exploring strategy, the mean over its runs of the overall error
    logged at step :data:`MEMORY_STEPS` [0] and at step [1] (each the latest
    evaluation at or before that step), and the mean of the per-run
    differences (late - early) with its 95 % Student's t interval. It holds
    when no strategy's mean difference is above 0 (a failure says whether
    that interval lies above 0 or includes it); strategies whose runs end
    before step [1] (e.g. ``reproduce --quick``) are named as not measured.
    """
    early, late = MEMORY_STEPS
    parts, failed, unmeasured = [], [], []
    for name, records in runs.items():
        if name not in STRATEGIES or STRATEGIES.get(name).offline or not records:
            continue
        pairs = []
        for run in records:
            at = {r.step: r.error for r in run}
            if early in at and late in at and math.isfinite(at[early]) and math.isfinite(at[late]):
                pairs.append((at[early], at[late]))
        if len(pairs) < len(records):
            unmeasured.append(name)
            continue
        e, lt = np.array(pairs).T
        diff, low, high = mean_interval((lt - e).tolist())
        ci = f" [{low:+.3f}, {high:+.3f}]" if math.isfinite(low) else ""
        parts.append(f"{name} {e.mean():.3f} -> {lt.mean():.3f} ({diff:+.3f}{ci}, n={len(pairs)})")
        if diff > 0:  # is the rise beyond the runs' noise? (its interval above 0)
            failed.append(f"{name}, significant" if low > 0 else f"{name}, interval includes 0")
    head = f"memory: mean error at step {late} against step {early}"
    if not parts:
        reach = ", ".join(unmeasured) or "no exploring strategy"
        return f"{head} not measured ({reach}: runs end before step {late})"
    verdict = f"FAILS: error above for {'; '.join(failed)}" if failed else "holds (not above)"
    line = f"{head}: {'; '.join(parts)}: {verdict}"
    if unmeasured:
        line += f"; not measured: {', '.join(unmeasured)}"
    return line


def report(
    out_dir: Path,
    env: Environment,
    specs: Sequence[RunSpec],
    summaries: Sequence[dict[str, Any]],
    *,
    imported: dict[str, list[tuple[StepRecord, ...]]] | None = None,
    target_error: float | None = None,
    window_s: float = 500.0,
    provenance: dict[str, Any] | None = None,
    warnings: Sequence[str] = (),
) -> ExperimentReport:
    """Curves, pictures, table and the results JSON of an experiment.

    Every output names what the overall error was measured against
    (``reference: ground-truth`` or ``reference: segmentation``, from
    :attr:`Environment.reference`) and repeats ``warnings``.

    Args:
        out_dir: the experiment folder.
        env: its environment.
        specs: its runs.
        summaries: their summaries (from :func:`execute`).
        imported: extra curves (e.g. reference logs) by name.
        target_error: error of the "time to reach" column; default the
            mean of the best final error and the initial error.
        window_s: sliding window of the time allocation (s).
        provenance: extra provenance fields (dataset path, command line).
        warnings: warnings of the inputs (e.g. :attr:`PixelCache.warnings`).
    """
    runs: dict[str, list[tuple[StepRecord, ...]]] = {
        **load_runs(out_dir, specs),
        **(imported or {}),
    }
    constant = {name for name in runs if name in STRATEGIES and STRATEGIES.get(name).offline}
    curves = error_curves(runs, constant=constant)
    if target_error is None:
        finals = [c.mean[-1] for c in curves.values()]
        starts = [c.mean[0] for c in curves.values() if not c.constant]
        target_error = float((min(finals) + (max(starts) if starts else max(finals))) / 2.0)
    table = summary_table(curves, runs, target_error=target_error, areas=env.areas)
    plot_error_curves(
        out_dir / "error_curves.png",
        curves,
        title=f"{env.name}: error rate evolution (reference: {env.reference})",
        ylabel=f"overall error (mean 1 - F1 vs {REFERENCE_WORDS[env.reference]})",
    )
    explored = {k: v for k, v in runs.items() if k not in constant and k in STRATEGIES}
    horizon = float(curves[next(iter(curves))].time_s[-1]) if curves else None
    plot_time_allocation(
        out_dir / "time_allocation.png", explored, env.areas, window_s=window_s, horizon_s=horizon
    )
    render_regions(
        out_dir / "regions.png",
        env.graph,
        grid=env.grid,
        labels=env.labels,
        unvisited=env.unvisited,
        region_area=env.region_area,
        title=f"{env.name}: regions and navigation graph",
    )
    scored = next((s for s in summaries if "eval_frames" in s), None)
    if scored is None:
        counted = f"{len(env.eval_frames)} held-out frames"
    else:  # the reference's rule: frames without a salient cell have no error
        counted = (
            f"{scored['eval_frames']} of the {len(env.eval_frames)} held-out frames, "
            f"{scored['eval_frames_left_out']} without a salient cell left out,"
        )
    caption = (
        f"reference: {env.reference} (overall error of {counted} against their "
        f"{REFERENCE_WORDS[env.reference]})\n"
    )
    if specs:  # which learner: the paper's forest, or a lighter one (reproduce --quick)
        first = specs[0]
        params = ", ".join(f"{k}={v}" for k, v in sorted(first.learner.params.items()))
        caption += (
            f"learner: {first.learner.name} ({params or 'defaults'}), "
            f"{first.config.samples_per_frame} pixels learnt a frame\n"
        )
    checks = {"discrimination": discrimination(summaries, table), "memory": memory_check(runs)}
    caption += "".join(line + "\n" for line in checks.values())
    caption += "".join(f"warning: {w}\n" for w in warnings)
    ahead = lead(curves, runs, "rliac")  # the paper's claim, in one line under the table
    leads = "" if ahead is None else "\n" + ahead.line() + "\n"
    (out_dir / "table.md").write_text(
        caption
        + "\n"
        + format_table(table, target_error)
        + leads
        + "\n"
        + comparison_markdown(curves),
        encoding="utf-8",
    )
    results = {
        "task": "exploration",
        "tool": "rliac-eval exploration",
        "tool_version": __version__,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "environment": env.summary(),
        "environment_sha256": env.fingerprint,
        "dataset_content_hash": env.source_hash,
        "reference": env.reference,
        "ground_truth": env.ground_truth,
        "ground_truth_hash": env.ground_truth_hash,
        "warnings": list(warnings),
        "python": platform.python_version(),
        "host_cpus": os.cpu_count(),
        "target_error": target_error,
        "table": table,
        "checks": checks,
        "rliac_lead": None if ahead is None else {**asdict(ahead), "leads": ahead.leads},
        "runs": list(summaries),
        "imported": sorted(imported or {}),
        **(provenance or {}),
    }
    for row in table:
        name = str(row["strategy"])
        curve = curves[name]
        Results(
            task="exploration",
            dataset=env.name,
            method=name,
            metrics={k: v for k, v in row.items() if k != "strategy"},
            curves={
                "error": {
                    "time_s": curve.time_s.tolist(),
                    "mean": curve.mean.tolist(),
                    "std": curve.std.tolist(),
                },
                # one value a run: what the tests over seeds compare
                "runs": _per_run(curve, runs.get(name, ()), env.areas),
            },
            provenance=Provenance(
                dataset_content_hash=env.source_hash,
                parameters={
                    "target_error": target_error,
                    "reference": env.reference,
                    "warnings": list(warnings),
                    "environment_sha256": env.fingerprint,
                    "runs": [s.as_dict() for s in specs if s.config.strategy == name],
                },
                seed=(provenance or {}).get("seed"),
                tool="rliac-eval exploration",
                ground_truth=env.ground_truth if env.reference == "ground-truth" else "",
                ground_truth_hash=env.ground_truth_hash if env.reference == "ground-truth" else "",
            ),
            main_metric="auc_mean",
            higher_is_better=False,
        ).save(out_dir / f"exploration-{name.replace(':', '_')}.json")
    path = out_dir / RESULTS_FILE
    path.parent.mkdir(exist_ok=True)
    atomic_write_text(path, json.dumps(results, indent=1, default=str))
    return ExperimentReport(curves, table, path)


def _per_run(
    curve: Curve, runs: Sequence[Sequence[StepRecord]], areas: Sequence[str]
) -> dict[str, list[float]]:
    """One value a run: the error area, and the share of each area when every run is there."""
    out = {"auc": np.asarray(curve.areas()).tolist()}
    if len(runs) == curve.runs.shape[0]:
        for area in areas:
            out[f"share_{area}"] = [area_share([run], area) for run in runs]
    return out


__all__ = [
    "ENV_FILE",
    "MEMORY_STEPS",
    "PIXELS_FILE",
    "REFERENCE_WORDS",
    "RESULTS_FILE",
    "RUNS_DIR",
    "RUN_CODE_MODULES",
    "RUN_LIBRARIES",
    "ExperimentReport",
    "RunSpec",
    "claim_output",
    "discrimination",
    "execute",
    "is_finished",
    "load_runs",
    "make_specs",
    "memory_check",
    "prepare_output",
    "report",
    "run_code_fingerprint",
    "run_one",
    "run_seed",
    "warm_up",
]
