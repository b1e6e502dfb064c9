#!/usr/bin/env bash
# The main job on the synthetic default, as a user with the real robot bag
# would run it: generate an ENSTA-style ROS 1 bag, convert it, inspect and
# verify it, segment it, learn ISL, score saliency maps, run a short
# exploration benchmark and write the leaderboard. Under 10 minutes here.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-demo}
BIN=.venv/bin
FRAMES=${DEMO_FRAMES:-400}
SIZE=${DEMO_SIZE:-640x480}
mkdir -p "$OUT"
step() { printf '\n== %s\n' "$*"; }
t0=$(date +%s)

step "1/8 generate a synthetic office building as an ENSTA-style ROS 1 bag"
$BIN/rliac-data synth "$OUT/bag" --building office --frames "$FRAMES" --size "$SIZE" \
  --format ensta-rosbag --seed 0 --force
bag=$(ls "$OUT"/bag/*.bag | head -n 1)

step "2/8 convert the bag into the unified MCAP schema"
# a robot bag holds images, depth, poses and the map: no ground truth, no eval split
$BIN/rliac-data convert "$bag" "$OUT/office.mcap" --force

step "3/8 ground truth through the annotation door, then inspect and verify"
# The generator wrote its exact truth beside the bag as an annotation file (what
# `rliac-data annotate` produces for a person); committed, it is a ground-truth
# layer holding the masks, boxes, areas and the eval split.
$BIN/rliac-data annotations commit "$bag.annotations.json" --dataset "$OUT/office.mcap" \
  -o "$OUT/office.gt.mcap" --force
$BIN/rliac-data info "$OUT/office.mcap" "$OUT/office.gt.mcap"
$BIN/rliac-data verify "$OUT/office.mcap"
$BIN/rliac-data verify "$OUT/office.gt.mcap"

step "4/8 depth segmentation (the learning signal) as a layer"
$BIN/rliac-data segment "$OUT/office.mcap" -o "$OUT/office.seg.mcap" --force

step "5/8 ISL: learn saliency online from the segmentation, predict the eval frames"
$BIN/rliac-eval isl "$OUT/office.mcap" "$OUT/office.gt.mcap" "$OUT/office.seg.mcap" \
  --out "$OUT/maps/isl" --seed 0

step "6/8 saliency ROC: ISL against the built-in baselines"
$BIN/rliac-eval saliency "$OUT/office.mcap" "$OUT/office.gt.mcap" "$OUT/office.seg.mcap" \
  --method "isl=$OUT/maps/isl" \
  --builtin bms,spectral,finegrained,segmentation --out "$OUT/results/saliency"

step "7/8 exploration: RL-IAC against its baselines on the synthetic long corridor"
# a lighter forest than the paper's (10 trees, 1 retrained a step, 5,000 samples) keeps
# this step under a minute; drop the --learner-param flags for the paper's settings
$BIN/rliac-eval exploration long-corridor --strategy rliac,uniform,schmidhuber,random \
  --runs 2 --steps 500 --seed 0 --jobs 2 --samples-per-frame 100 \
  --learner-param n_trees=10 --learner-param trees_per_update=1 --learner-param max_samples=5000 \
  --out "$OUT/results/exploration"

step "8/8 leaderboard"
$BIN/rliac-eval leaderboard "$OUT/results" --format md --out "$OUT/leaderboard.md"
cat "$OUT/leaderboard.md"
printf '\ndemo finished in %ss; outputs in %s/\n' "$(( $(date +%s) - t0 ))" "$OUT"
