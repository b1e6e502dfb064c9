"""Issue 21 item 5: the paper's findings, the ablation of the fixes, the sweep of empty rooms.

Each mode runs ``rliac-eval exploration``'s own experiment
(:func:`~rliac_eval.exploration.experiment.run_experiment`, resumable: a
stopped run picks up its finished runs) into its own folder under
``--cache`` and prints one table from the experiment's curves, with the
intervals and tests of :mod:`rliac_eval.exploration.compare`.

- ``findings``: the area under the error curve per strategy on the short
  corridor, the long corridor and the ENSTA-like office, the paper's 10 runs
  x 3000 steps with the paper's learner (ExperimentOptions' defaults), mean
  with its standard error and 95 % t interval, and the share of grabbed
  frames in corridors.
- ``ablation``: on the long corridor, 5 runs, the RL-IAC - uniform gap of
  the area with each of issue 21's changes switched back one at a time
  (and issue 22's building size), against the defaults.
- ``sweep``: the same gap against the share of rooms made empty by the
  generator (0, 25, 50, 75 %; beyond the paper).

Any size other than the paper's (``--runs``, ``--steps``, ``--frames``,
``--size``, ``--strategies``, ``--buildings``, ``--eval-every``) is printed
above every table as "NOT the paper's sizes".
"""

from __future__ import annotations

import math
import resource
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rliac_data.synth import generate
from rliac_eval.exploration.compare import area_gap, gap_change
from rliac_eval.exploration.experiment import ExperimentOptions, ExperimentReport, run_experiment
from rliac_eval.exploration.strategies import STRATEGIES
from rliac_eval.reproduce.plan import LIGHT_FOREST
from rliac_eval.stats import holm
from rliac_eval.stats.seeds import mean_interval

#: Every strategy of the paper's figure plus IAC and the offline line, in the registry's names.
STRATEGY_NAMES = ("rliac", "iac", "uniform", "schmidhuber", "random", "offline")
#: The paper's three exploration datasets' stand-ins (PAPER.md 9, V-B).
BUILDINGS = ("short-corridor", "long-corridor", "office")
#: The paper's runs and steps (fig:RLIACExplorationStratgy: 10 runs of 3000 iterations).
PAPER_RUNS, PAPER_STEPS = 10, 3000
#: Runs of the ablation and the sweep (issue 21 item 5).
GAP_RUNS = 5
#: Image size of the exploration buildings since issue 22.
DEFAULT_SIZE = (160, 120)
#: Shares of rooms made empty in the sweep.
SWEEP_SHARES = (0.0, 0.25, 0.5, 0.75)
#: Frames of the buildings before issue 22 (the ablation's "small buildings" row).
SMALL_FRAMES = 300


@dataclass(frozen=True)
class Sizes:
    """What the command line asked for, and how it departs from the paper's sizes."""

    runs: int
    steps: int
    frames: int | None
    size: tuple[int, int]
    strategies: tuple[str, ...]
    buildings: tuple[str, ...]
    eval_every: int
    jobs: int
    cache: Path
    departures: tuple[str, ...] = field(default=())

    def label(self) -> str:
        """One line: the paper's sizes, or which ones are not."""
        if not self.departures:
            return "sizes: the paper's (runs, steps, frames, learner)"
        return "NOT the paper's sizes: " + "; ".join(self.departures)


def sizes_from(args: Any, paper_runs: int) -> Sizes:
    """:class:`Sizes` of the parsed command line, with every departure from the paper named."""
    runs = args.runs if args.runs is not None else paper_runs
    size = tuple(int(v) for v in args.size.split("x")) if args.size else DEFAULT_SIZE
    strategies = tuple(args.strategies.split(",")) if args.strategies else STRATEGY_NAMES
    buildings = tuple(args.buildings.split(",")) if args.buildings else BUILDINGS
    unknown = [s for s in strategies if s not in STRATEGIES]
    if unknown:
        raise SystemExit(
            f"error: unknown strategies {unknown}; expected some of {', '.join(STRATEGIES)}"
        )
    wrong = [b for b in buildings if b not in BUILDINGS]
    if wrong:
        raise SystemExit(
            f"error: unknown buildings {wrong}; expected some of {', '.join(BUILDINGS)}"
        )
    out = []
    if runs != paper_runs:
        whose = "paper" if paper_runs == PAPER_RUNS else "issue 21"
        out.append(
            f"--runs {runs} ({whose}: {paper_runs})"
            if whose != "paper"
            else f"--runs {runs} (paper {paper_runs})"
        )
    if args.steps != PAPER_STEPS:
        out.append(f"--steps {args.steps} (paper {PAPER_STEPS})")
    if args.frames is not None:
        out.append(f"--frames {args.frames} (paper: each building's own, 1055/2780/4000)")
    if size != DEFAULT_SIZE:
        out.append(f"--size {size[0]}x{size[1]} (default 160x120)")
    if strategies != STRATEGY_NAMES:
        out.append(f"--strategies {','.join(strategies)} (all: {','.join(STRATEGY_NAMES)})")
    if buildings != BUILDINGS:
        out.append(f"--buildings {','.join(buildings)} (all: {','.join(BUILDINGS)})")
    if args.eval_every != 1:
        out.append(f"--eval-every {args.eval_every} (default 1)")
    return Sizes(
        runs, args.steps, args.frames, (size[0], size[1]), strategies, buildings,
        args.eval_every, args.jobs, args.cache, tuple(out),
    )  # fmt: skip


def _cpu_s() -> float:
    """CPU time (s) of this process and its finished children (the process pool's workers)."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _run(options: ExperimentOptions, what: str) -> tuple[ExperimentReport, float]:
    """One experiment, timed (wall and CPU printed); returns its report and wall seconds."""
    print(f"{what}: running into {options.out} ...", flush=True)
    t0, cpu0 = time.perf_counter(), _cpu_s()
    rep = run_experiment(options)
    wall, cpu = time.perf_counter() - t0, _cpu_s() - cpu0
    print(f"{what}: took {wall:.0f} s wall, {cpu:.0f} s CPU (table: {options.out / 'table.md'})",
          flush=True)  # fmt: skip
    return rep, wall


#: What a folder's experiment reads before its runs: the generated building and the pixel cache.
_INPUTS = ("*.mcap", "*.mcap.key", "pixels.npz", "pixels.key")


def _seed_folder(folder: Path, *donors: Path) -> None:
    """Give ``folder`` the building and pixel cache of the first of ``donors`` that has them.

    The experiment checks their keys and makes them again if they do not
    match, so this only saves generating and featurising the same building
    once per ablation row (hours at the paper's sizes). Keys are copied
    after their files.
    """
    donor = next((d for d in donors if (d / "pixels.key").exists()), None)
    if donor is None or donor == folder:
        return
    folder.mkdir(parents=True, exist_ok=True)
    for pattern in _INPUTS:
        for src in donor.glob(pattern):
            dst = folder / src.name
            if not dst.exists():  # a copy, not a link: a rewrite here must not touch the donor
                shutil.copy2(src, dst)


def _options(
    s: Sizes, building: str, out: Path, strategies: Sequence[str], **kw: Any
) -> ExperimentOptions:
    return ExperimentOptions(
        env=building, out=out, strategies=tuple(strategies), runs=s.runs, steps=s.steps,
        frames=s.frames, size=s.size, jobs=s.jobs, eval_every=s.eval_every, quiet=True,
        force=True, **kw,
    )  # fmt: skip


def _fmt(x: float, spec: str = ".4f") -> str:
    return format(x, spec) if math.isfinite(x) else "-"


def _areas(rep: ExperimentReport, strategy: str) -> np.ndarray:
    return np.asarray(rep.curves[strategy].areas(), dtype=float)


def _rliac_gaps(rep: ExperimentReport) -> list[dict[str, Any]]:
    """Print RL-IAC's area minus every other strategy's (Holm over the pairs); return them.

    The offline line (one constant curve, no runs to resample) has no test.
    """
    if "rliac" not in rep.curves:
        return []
    others = [n for n, c in rep.curves.items() if n != "rliac" and not c.constant]
    gaps = [area_gap(_areas(rep, "rliac"), _areas(rep, n)) for n in others]
    adjusted = holm([g.p for g in gaps])
    print(f"  RL-IAC - each (negative: RL-IAC learns faster); exact permutation test, "
          f"Holm over the {len(gaps)} pairs")  # fmt: skip
    rows = []
    for name, g, q in zip(others, gaps, adjusted, strict=True):
        print(f"    RL-IAC - {name:<11} {g.difference:+.4f} [{_fmt(g.low, '+.4f')}, "
              f"{_fmt(g.high, '+.4f')}] (permutation p {g.p:.3g}, smallest possible {g.p_min:.3g}; "
              f"Holm {q:.3g})")  # fmt: skip
        rows.append({"against": name, "gap": g.difference, "se": g.se, "low": g.low,
                     "high": g.high, "p": g.p, "p_min": g.p_min, "p_holm": float(q)})  # fmt: skip
    return rows


def findings(s: Sizes) -> dict[str, Any]:
    """Area under the error curve per strategy and building, with intervals and corridor share."""
    print(f"findings: {s.label()}", flush=True)
    out: dict[str, Any] = {"label": s.label()}
    total = time.perf_counter()
    for building in s.buildings:
        rep, wall = _run(_options(s, building, s.cache / "findings" / building, s.strategies),
                         f"findings {building}")  # fmt: skip
        rows = {str(r["strategy"]): r for r in rep.table}
        print(f"\n{building}: area under the error curve (lower = faster learning); {s.label()}")
        print(f"  {'strategy':<12} {'runs':>4} {'area':>8} {'se':>8} {'95% t interval':>20} "
              f"{'corridor share':>15}")  # fmt: skip
        table = []
        for name, curve in rep.curves.items():
            areas = np.asarray(curve.areas(), dtype=float)
            mean, low, high = mean_interval(areas.tolist())
            se = float(areas.std(ddof=1) / math.sqrt(areas.size)) if areas.size > 1 else math.nan
            share = float(rows.get(name, {}).get("share_corridor", math.nan))
            print(f"  {name:<12} {areas.size:>4} {mean:8.4f} {_fmt(se):>8} "
                  f"{'[' + _fmt(low) + ', ' + _fmt(high) + ']':>20} {_fmt(share, '.3f'):>15}")  # fmt: skip
            table.append({"strategy": name, "runs": int(areas.size), "area": mean, "se": se,
                          "low": low, "high": high, "share_corridor": share})  # fmt: skip
        gaps = _rliac_gaps(rep)
        print(f"  ({building}: {wall:.0f} s wall)", flush=True)
        out[building] = {"table": table, "gaps": gaps, "wall_s": wall}
    out["wall_s"] = time.perf_counter() - total
    print(f"findings: {time.perf_counter() - total:.0f} s wall in all", flush=True)
    return out


@dataclass(frozen=True)
class Factor:
    """One row of the ablation: a change switched back (ExperimentOptions fields to replace)."""

    name: str
    change: dict[str, Any]


#: Issue 21's changes (items 1-3) and issue 22's buildings, each switched back alone.
FACTORS = (
    Factor("defaults (issue 21 items 1-3, issue 22's buildings)", {}),
    Factor("item 1 back: frames without salient label scored 0/1", {"score_empty_frames": True}),
    Factor("item 1 back: random decisions take one edge, no jumps", {"random_jumps": False}),
    Factor("item 2 back: the episodes in lockstep", {"planner": "lockstep"}),
    Factor("item 2's alternative: --planner exact", {"planner": "exact"}),
    Factor(
        "item 3 back: the light forest (10 trees, 5,000 samples, 100 px)",
        {"learner_params": dict(LIGHT_FOREST), "samples_per_frame": 100},
    ),
    Factor(f"issue 22 back: {SMALL_FRAMES}-frame buildings", {"frames": SMALL_FRAMES}),
)


def _gap_table(
    title: str,
    s: Sizes,
    reps: Sequence[tuple[str, ExperimentReport, float]],
    *,
    against_first: bool,
) -> list[dict[str, Any]]:
    """Print the RL-IAC - uniform gap of each row (Holm over the rows); return the rows.

    ``against_first``: also print how much each later row moves the gap from
    the first row's (:func:`gap_change`, Holm over those rows), the
    ablation's question "which factor moves the gap".
    """
    gaps = [area_gap(_areas(r, "rliac"), _areas(r, "uniform")) for _, r, _ in reps]
    adjusted = holm([g.p for g in gaps])
    print(f"\n{title}; {s.label()}")
    print(f"  {'':<66} {'gap':>8} {'se':>7} {'95% Welch t interval':>20}  "
          f"permutation test     Holm   wall")  # fmt: skip
    rows = []
    for (label, _, wall), g, q in zip(reps, gaps, adjusted, strict=True):
        print(f"  {label:<66} {g.difference:+8.4f} {_fmt(g.se):>7} [{_fmt(g.low, '+.4f')}, "
              f"{_fmt(g.high, '+.4f')}]  p {g.p:.3g} (min {g.p_min:.3g})  {q:6.3g}  {wall:5.0f} s")  # fmt: skip
        rows.append({"label": label, "gap": g.difference, "se": g.se, "low": g.low,
                     "high": g.high, "p": g.p, "p_min": g.p_min, "p_holm": float(q),
                     "wall_s": wall})  # fmt: skip
    if against_first and len(reps) > 1:
        base = reps[0][1]
        changes = [
            gap_change(_areas(r, "rliac"), _areas(r, "uniform"),
                       _areas(base, "rliac"), _areas(base, "uniform"))
            for _, r, _ in reps[1:]
        ]  # fmt: skip
        moved = holm([c.p for c in changes])
        print(f"\n  how much each row moves the gap from the first row's "
              f"({reps[0][0]}): Welch t of the four groups' contrast, Holm over {len(changes)} rows")  # fmt: skip
        print(
            f"  {'':<66} {'change':>8} {'se':>7} {'95% Welch t interval':>20}  {'t test p':>9}  Holm"
        )
        for (label, _, _), c, q, row in zip(reps[1:], changes, moved, rows[1:], strict=True):
            print(f"  {label:<66} {c.change:+8.4f} {_fmt(c.se):>7} [{_fmt(c.low, '+.4f')}, "
                  f"{_fmt(c.high, '+.4f')}]  {_fmt(c.p, '.3g'):>9}  {_fmt(float(q), '.3g'):>6}")  # fmt: skip
            row.update({"change": c.change, "change_se": c.se, "change_low": c.low,
                        "change_high": c.high, "change_p": c.p, "change_p_holm": float(q)})  # fmt: skip
    return rows


def ablation(s: Sizes) -> dict[str, Any]:
    """The RL-IAC - uniform gap on the long corridor with each change switched back alone."""
    print(f"ablation: {s.label()}", flush=True)
    reps: list[tuple[str, ExperimentReport, float]] = []
    for k, f in enumerate(FACTORS):
        change = dict(f.change)
        if "frames" in change and s.frames is not None:
            print(f"ablation {f.name}: not run (--frames {s.frames} given: every row is that size)")
            continue
        folder = s.cache / "ablation" / f"factor{k}"
        if not ({"frames", "empty_share"} & set(change)):
            # the defaults' row ran first; --findings' long corridor is the same building
            _seed_folder(
                folder, s.cache / "ablation" / "factor0", s.cache / "findings" / "long-corridor"
            )
        options = replace(
            _options(s, "long-corridor", folder, ("rliac", "uniform")),
            **change,
        )
        rep, wall = _run(options, f"ablation {f.name}")
        reps.append((f.name, rep, wall))
    rows = _gap_table(
        "ablation, long corridor: RL-IAC - uniform area (negative: RL-IAC learns faster)",
        s, reps, against_first=True,
    )  # fmt: skip
    return {"label": s.label(), "rows": rows}


def emptied(building: str, share: float, s: Sizes) -> tuple[str, int]:
    """Which rooms a share empties and how many of the building's room regions that is (cheap)."""
    b = generate(building, frames=s.frames, seed=0, size=s.size, empty_share=share)
    names = {b.layout.plan.rooms[r].area for r in b.empty_rooms}
    regions = b.regions.region_area if b.regions is not None else {}
    rooms = [r for r, a in regions.items() if a != "corridor"]
    n = sum(1 for r in rooms if regions[r] in names)
    return f"{len(b.empty_rooms)} rooms, {n} of {len(rooms)} room regions", n


def sweep(s: Sizes, shares: Sequence[float] = SWEEP_SHARES) -> dict[str, Any]:
    """The RL-IAC - uniform gap on the long corridor against the share of rooms made empty."""
    print(f"sweep: {s.label()}", flush=True)
    reps: list[tuple[str, ExperimentReport, float]] = []
    for share in shares:
        what, _ = emptied("long-corridor", share, s)
        folder = s.cache / "sweep" / f"empty{round(100 * share)}"
        if share == 0.0:  # the defaults' building: made already by --findings or --ablation
            _seed_folder(
                folder, s.cache / "ablation" / "factor0", s.cache / "findings" / "long-corridor"
            )
        options = _options(s, "long-corridor", folder, ("rliac", "uniform"), empty_share=share)
        rep, wall = _run(options, f"sweep {share:.0%} empty")
        reps.append((f"{share:.0%} of the rooms empty ({what})", rep, wall))
    title = "sweep, long corridor: RL-IAC - uniform area against the share of empty rooms"
    return {"label": s.label(), "rows": _gap_table(title, s, reps, against_first=False)}


MODES: dict[str, tuple[Callable[[Sizes], dict[str, Any]], int]] = {
    "findings": (findings, PAPER_RUNS),
    "ablation": (ablation, GAP_RUNS),
    "sweep": (sweep, GAP_RUNS),
}


def add_arguments(parser: Any) -> None:
    """The findings modes' options (benchmarks/exploration.py)."""
    g = parser.add_argument_group("findings, ablation, sweep (issue 21 item 5)")
    g.add_argument("--findings", action="store_true", help="area per strategy on the 3 buildings")
    g.add_argument("--ablation", action="store_true", help="RL-IAC - uniform gap, changes back")
    g.add_argument("--sweep", action="store_true", help="that gap against the share of empty rooms")
    g.add_argument("--runs", type=int, default=None,
                   help="runs a strategy (paper: 10 for --findings; 5 for --ablation/--sweep)")  # fmt: skip
    g.add_argument(
        "--strategies", default=None, help=f"comma list (default {','.join(STRATEGY_NAMES)})"
    )
    g.add_argument("--buildings", default=None, help=f"comma list (default {','.join(BUILDINGS)})")
    g.add_argument(
        "--eval-every", type=int, default=1, help="overall error every n steps (default 1)"
    )


def run_modes(args: Any) -> dict[str, Any]:
    """Run each mode asked for; return its figures by mode."""
    out = {}
    for name, (fn, paper_runs) in MODES.items():
        if getattr(args, name):
            s = sizes_from(args, paper_runs)
            if s.runs < 2 or s.steps < 1:
                raise SystemExit(
                    "error: expected --runs >= 2 (intervals need two) and --steps >= 1"
                )
            out[name] = fn(s)
    return out


__all__ = ["BUILDINGS", "FACTORS", "STRATEGY_NAMES", "Sizes", "add_arguments", "run_modes"]
