"""Benchmark of the saliency evaluation (issue 6).

On N frames of 640x480 8-bit PNG maps with 640x480 PNG ground truth:

1. our evaluation (read maps + ground truth, histogram, every metric) against
   sklearn's ``roc_curve`` + ``auc`` on the same pixels (target: >= 10x faster);
   sklearn runs on a subset (its memory grows with pixels) and is scaled
   linearly to N frames, which favours sklearn (its sort is n log n);
2. our evaluation against the bare cost of decoding the same PNGs, on one
   process, wall and CPU (target: total within 1.5x of decode time; a ratio
   that holds on any machine, issue 17): ``--rounds`` interleaved rounds, the
   median ratio and its spread, and where the CPU time beyond decoding goes;
3. peak memory of the evaluation on N vs N/10 frames, each in a fresh
   subprocess (target: within 1.2x).

Run: ``.venv/bin/python benchmarks/roc.py`` (300 frames) or ``--quick`` (60).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from _baseline import spread  # noqa: E402

W, H = 640, 480


def make_data(folder: Path, n: int, seed: int = 0) -> tuple[Path, Path, Path]:
    """A tiny base dataset (names only), PNG maps and PNG ground truth for ``n`` frames."""
    import cv2

    from rliac_data.camera import Camera
    from rliac_data.frame import Frame
    from rliac_data.mcap.writer import DatasetWriter

    rng = np.random.default_rng(seed)
    maps, gts = folder / "maps", folder / "gt"
    maps.mkdir(parents=True)
    gts.mkdir()
    masks = {}
    yy, xx = np.mgrid[0:H, 0:W]
    dataset = folder / "names.mcap"
    with DatasetWriter(dataset, dataset_name="bench", camera=Camera.kinect(64, 48)) as w:
        for k in range(n):
            name = f"seq/frame_{k:04d}"
            cx, cy, r = rng.uniform(100, 540), rng.uniform(100, 380), rng.uniform(30, 90)
            inside = (xx - cx) ** 2 + (yy - cy) ** 2 < r * r
            ring = (xx - cx) ** 2 + (yy - cy) ** 2 < (r + 4) ** 2
            gt = np.where(inside, 255, np.where(ring, 128, 0)).astype(np.uint8)
            smap = np.clip(inside * 40 + 90 + rng.normal(0, 50, (H, W)), 0, 255).astype(np.uint8)
            smap = cv2.GaussianBlur(smap, (5, 5), 0)  # PNG-compressible like real maps
            (maps / "seq").mkdir(exist_ok=True)
            cv2.imwrite(str(maps / "seq" / f"frame_{k:04d}.png"), smap)
            cv2.imwrite(str(gts / f"frame_{k:04d}.png"), gt)
            masks[name] = f"gt/frame_{k:04d}.png"
            w.write_frame(
                Frame(
                    name=name,
                    stamp_ns=(k + 1) * 100_000_000,
                    rgb=np.zeros((48, 64, 3), np.uint8),
                    depth_mm=np.zeros((48, 64), np.uint16),
                )
            )
    annotations = folder / "annotations.json"
    annotations.write_text(json.dumps({"masks": masks}))
    return dataset, maps, annotations


def our_eval(
    dataset: Path, maps: Path, annotations: Path, jobs: int = 1
) -> tuple[float, float, float]:
    """(wall s, CPU s of this process, AUC) of the full evaluation job."""
    from rliac_eval.maps import MapSource
    from rliac_eval.saliency import evaluate_saliency

    t0, c0 = time.perf_counter(), time.process_time()
    [ev] = evaluate_saliency(
        [dataset], [MapSource("m", "folder", maps)], split="all", annotations=annotations, jobs=jobs
    )
    return time.perf_counter() - t0, time.process_time() - c0, ev.scores.auc


def decode_only(maps: Path, annotations: Path) -> tuple[float, float]:
    """(wall s, CPU s) to decode every map and ground-truth PNG (cv2.imread, one process)."""
    import cv2

    files = sorted((maps / "seq").glob("*.png"))
    gts = sorted((annotations.parent / "gt").glob("*.png"))
    t0, c0 = time.perf_counter(), time.process_time()
    for f in [*files, *gts]:
        cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
    return time.perf_counter() - t0, time.process_time() - c0


def breakdown(maps: Path, annotations: Path) -> dict[str, float]:
    """CPU s of the evaluation's parts on the same files: decoding, then per-frame counting."""
    from rliac_eval.maps import read_map_png
    from rliac_eval.metrics.counts import histogram, to_codes
    from rliac_eval.saliency import gt_labels, is_constant

    files = sorted((maps / "seq").glob("*.png"))
    gts = sorted((annotations.parent / "gt").glob("*.png"))
    c0 = time.process_time()
    pairs = [(read_map_png(f), read_map_png(g)) for f, g in zip(files, gts, strict=True)]
    c1 = time.process_time()
    for smap, gt in pairs:
        labels = gt_labels(gt)
        is_constant(smap)
        codes, n_bins = to_codes(smap)
        histogram(codes, labels, n_bins)
    return {"decode": c1 - c0, "counts": time.process_time() - c1}


def load_pixels(maps: Path, annotations: Path, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Scores and labels of the non-ignored pixels of the first ``n`` frames."""
    import cv2

    files = sorted((maps / "seq").glob("*.png"))[:n]
    gts = sorted((annotations.parent / "gt").glob("*.png"))[:n]
    scores, labels = [], []
    for f, g in zip(files, gts, strict=True):
        smap = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
        gt = cv2.imread(str(g), cv2.IMREAD_UNCHANGED)
        keep = gt != 128
        scores.append(smap[keep])
        labels.append(gt[keep] == 255)
    return np.concatenate(scores), np.concatenate(labels)


def child(folder: Path) -> None:
    """Print the peak RSS (MiB) of one evaluation of the data made in ``folder``."""
    our_eval(folder / "names.mcap", folder / "maps", folder / "annotations.json")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    print(json.dumps({"peak_mib": peak / 1024}))


def peak_in_subprocess(folder: Path) -> float:
    """Peak RSS (MiB) of a fresh process evaluating the data in ``folder``."""
    out = subprocess.run(
        [sys.executable, __file__, "--child", str(folder)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return float(json.loads(out.strip().splitlines()[-1])["peak_mib"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="60 frames instead of 300")
    parser.add_argument("--frames", type=int, default=None)
    parser.add_argument("--rounds", type=int, default=5, help="interleaved rounds (>= 3)")
    parser.add_argument("--child", type=Path, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        child(args.child)
        return
    n = args.frames or (60 if args.quick else 300)
    subset = max(5, n // 10)
    from sklearn.metrics import auc, roc_curve

    from rliac_eval.metrics import roc_auc

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        dataset, maps, annotations = make_data(Path(tmp), n)
        print(
            f"data: {n} frames of {W}x{H} 8-bit PNG maps + GT, made in {time.perf_counter() - t0:.1f} s"
        )

        # Interleaved rounds on one process: each round's ratio, then their median and spread.
        # OpenCV on one thread (one process, one core): its pool threads would add their CPU
        # time, spinning included, to ours; one round with its default is printed beside.
        import cv2

        default_threads = cv2.getNumThreads()
        our_eval(dataset, maps, annotations)  # imports and first-call costs out of the rounds
        pooled = (decode_only(maps, annotations), our_eval(dataset, maps, annotations))
        cv2.setNumThreads(1)
        decodes, runs = [], []
        for _ in range(args.rounds):
            decodes.append(decode_only(maps, annotations))
            runs.append(our_eval(dataset, maps, annotations))
        decode = statistics.median(d[0] for d in decodes)
        decode_cpu = statistics.median(d[1] for d in decodes)
        ours = statistics.median(r[0] for r in runs)
        ours_cpu = statistics.median(r[1] for r in runs)
        wall_ratios = [r[0] / d[0] for r, d in zip(runs, decodes, strict=True)]
        cpu_ratios = [r[1] / d[1] for r, d in zip(runs, decodes, strict=True)]
        our_auc = runs[0][2]
        parts = breakdown(maps, annotations)
        cv2.setNumThreads(default_threads)
        ours2 = our_eval(dataset, maps, annotations, jobs=2)[0]

        scores, labels = load_pixels(maps, annotations, subset)
        t0 = time.perf_counter()
        fpr, tpr, _ = roc_curve(labels, scores)
        sk_auc = auc(fpr, tpr)
        sk_subset = time.perf_counter() - t0
        t0 = time.perf_counter()
        ours_subset = roc_auc(scores, labels)
        ours_compute_subset = time.perf_counter() - t0
        del scores, labels
    sk_scaled = sk_subset * n / subset
    print(f"our evaluation, {n} frames, 1 process:    {ours:7.2f} s  (AUC {our_auc:.4f})")
    print(f"our evaluation, {n} frames, --jobs 2:     {ours2:7.2f} s")
    print(f"decode the PNGs only (maps + GT):         {decode:7.2f} s")
    for name, ratios in (("wall", wall_ratios), ("CPU ", cpu_ratios)):
        med = statistics.median(ratios)
        print(
            f"  ratio ours / decode, {name} = {med:.2f}, {len(ratios)} rounds {spread(ratios, '.2f')}"
            f"  (target <= 1.5: {'met' if med <= 1.5 else 'NOT met'})"
        )
    print(
        f"  with OpenCV's {default_threads} threads (one round): wall "
        f"{pooled[1][0] / pooled[0][0]:.2f}, CPU {pooled[1][1] / pooled[0][1]:.2f}"
    )
    print(f"  ours {ours_cpu:.2f} s CPU vs decoding {decode_cpu:.2f} s; where ours goes, CPU s:")
    print(
        f"    PNG decoding {parts['decode']:.2f}, labels + constant check + histograms "
        f"{parts['counts']:.2f}, the rest (frames, paths, metrics) "
        f"{max(0.0, ours_cpu - parts['decode'] - parts['counts']):.2f}"
    )
    print(
        f"sklearn roc_curve + auc on {subset} frames:  {sk_subset:7.2f} s "
        f"(AUC {sk_auc:.6f}; ours on the same pixels {ours_subset:.6f}, "
        f"compute only {ours_compute_subset:.3f} s)"
    )
    print(f"sklearn scaled to {n} frames (linear):     {sk_scaled:7.2f} s")
    metric_ratio = sk_subset / ours_compute_subset
    print(
        f"  ratio sklearn / ours, metric on the same in-memory pixels = {metric_ratio:.1f}x "
        f"(target >= 10: {'met' if metric_ratio >= 10 else 'NOT met'})"
    )
    end_to_end = (decode + sk_scaled) / ours
    print(
        f"  ratio (decode + sklearn) / ours, end to end, {n} frames = {end_to_end:.1f}x "
        "(PNG decoding bounds both)"
    )
    small = max(3, n // 10)
    with tempfile.TemporaryDirectory() as tmp_small, tempfile.TemporaryDirectory() as tmp_big:
        make_data(Path(tmp_small), small)
        make_data(Path(tmp_big), n)
        peak_small = peak_in_subprocess(Path(tmp_small))
        peak_big = peak_in_subprocess(Path(tmp_big))
    print(f"peak RSS, {small} frames: {peak_small:7.1f} MiB; {n} frames: {peak_big:7.1f} MiB")
    print(
        f"  ratio = {peak_big / peak_small:.3f}  (target <= 1.2: "
        f"{'met' if peak_big / peak_small <= 1.2 else 'NOT met'})"
    )


if __name__ == "__main__":
    main()
