#!/usr/bin/env bash
# The main job on the synthetic default, as a user with the real robot bag
# would run it: generate an ENSTA-style ROS 1 bag, convert it, inspect and
# verify it, segment it, learn ISL, score saliency maps, run a short
# exploration benchmark, write the leaderboard and the report. Under 10 minutes here.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-demo}
BIN=.venv/bin
FRAMES=${DEMO_FRAMES:-400}
SIZE=${DEMO_SIZE:-640x480}
mkdir -p "$OUT"
n=0
step() { n=$((n + 1)); printf '\n== %s. %s\n' "$n" "$*"; }
t0=$(date +%s)

step "generate a synthetic office building as an ENSTA-style ROS 1 bag"
$BIN/rliac-data synth "$OUT/bag" --building office --frames "$FRAMES" --size "$SIZE" \
  --format ensta-rosbag --seed 0 --force
bag=$(ls "$OUT"/bag/*.bag | head -n 1)

step "convert the bag into the unified MCAP schema"
# a robot bag holds images, depth, poses and the map: no ground truth, no eval split
$BIN/rliac-data convert "$bag" "$OUT/office.mcap" --force

step "ground truth through the annotation door, then inspect and verify"
# The generator wrote its exact truth beside the bag as an annotation file (what
# `rliac-data annotate` produces for a person); committed, it is a ground-truth
# layer holding the masks, boxes, areas and the eval split.
$BIN/rliac-data annotations commit "$bag.annotations.json" --dataset "$OUT/office.mcap" \
  -o "$OUT/office.gt.mcap" --force
$BIN/rliac-data info "$OUT/office.mcap" "$OUT/office.gt.mcap"
$BIN/rliac-data verify "$OUT/office.mcap"
$BIN/rliac-data verify "$OUT/office.gt.mcap"

step "depth segmentation (the learning signal) as a layer"
$BIN/rliac-data segment "$OUT/office.mcap" -o "$OUT/office.seg.mcap" --force

step "annotation as a person starts it: select, bootstrap, agreement with the truth"
# What `rliac-data annotate` does on the bare recording before it opens the browser
# annotator: select 20 frames (stratified by sequence, seeded), bootstrap each from the
# depth segmentation (no boxes yet: a person draws them); then how far that bootstrap
# is from the truth, i.e. how much a person would have to correct.
mkdir -p "$OUT/annotations" && rm -f "$OUT/annotations/bootstrap.json"  # a fresh campaign
$BIN/rliac-data annotate "$OUT/office.mcap" "$OUT/office.seg.mcap" \
  --out "$OUT/annotations/bootstrap.json" --select 20 --seed 0 --no-serve --who demo -q
$BIN/rliac-data annotations truth "$OUT/office.mcap" "$OUT/office.gt.mcap" \
  --out "$OUT/annotations/truth.json" --like "$OUT/annotations/bootstrap.json" --force
$BIN/rliac-data annotations agree "$OUT/annotations/bootstrap.json" "$OUT/annotations/truth.json"

step "ISL: learn saliency online from the segmentation, predict the eval frames"
$BIN/rliac-eval isl "$OUT/office.mcap" "$OUT/office.gt.mcap" "$OUT/office.seg.mcap" \
  --out "$OUT/maps/isl" --seed 0

step "saliency ROC: ISL against the built-in baselines"
$BIN/rliac-eval saliency "$OUT/office.mcap" "$OUT/office.gt.mcap" "$OUT/office.seg.mcap" \
  --method "isl=$OUT/maps/isl" \
  --builtin bms,spectral,finegrained,segmentation --out "$OUT/results/saliency"

step "box proposals: EdgeBoxes re-ranked by ISL and BMS, SegBoxes (detection rate)"
$BIN/rliac-eval boxes "$OUT/office.mcap" "$OUT/office.gt.mcap" "$OUT/office.seg.mcap" \
  --method "isl=$OUT/maps/isl" --proposals eb,eb+isl,eb+bms,segboxes,eb+isl+sb \
  --cache "$OUT/cache/proposals" --out "$OUT/results/boxes"

step "exploration: RL-IAC against its baselines on the synthetic long corridor"
# The paper's 3000 steps with a lighter forest than the paper's (10 trees, 1 retrained a
# step, 5,000 samples): 154 s CPU in all, about 1.5 min on 2 idle cores (before the
# compiled forest and planner the 8 runs cost 113 s CPU at 500 steps, where RL-IAC was
# still in its R-MAX phase). The line under the table says whether RL-IAC leads and from
# which step on. Drop the --learner-param flags for the paper's forest (about 80 ms a
# step: 3000 steps x 8 runs do not fit the demo).
# 300 frames at 160x120, not the building's own 2780 (the default since issue 22: the paper's
# size, about 2 min more of generation and segmentation).
$BIN/rliac-eval exploration long-corridor --strategy rliac,uniform,schmidhuber,random \
  --frames 300 --size 160x120 \
  --runs 2 --steps "${DEMO_STEPS:-3000}" --seed 0 --jobs 2 --samples-per-frame 100 \
  --learner-param n_trees=10 --learner-param trees_per_update=1 --learner-param max_samples=5000 \
  --out "$OUT/results/exploration"

step "leaderboard"
$BIN/rliac-eval leaderboard "$OUT/results" --format md --out "$OUT/leaderboard.md"
cat "$OUT/leaderboard.md"

step "report: every figure, the tables, sample frames and provenance in one HTML file"
$BIN/rliac-eval report "$OUT/results" -o "$OUT/report.html" --title "rliac demo" \
  --gallery-dataset "$OUT/office.mcap" --gallery-dataset "$OUT/office.gt.mcap" \
  --gallery-dataset "$OUT/office.seg.mcap" --gallery-dataset "$OUT/results/boxes/proposals.mcap" \
  --gallery-map "isl=$OUT/maps/isl" --gallery-map bms
printf '\ndemo finished in %ss; outputs in %s/\n' "$(( $(date +%s) - t0 ))" "$OUT"
printf 'report: %s (open it in a browser)\n' "$(cd "$OUT" && pwd)/report.html"
