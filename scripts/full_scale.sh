#!/usr/bin/env bash
# The paper's full interruption grid (2 distributions x 20 cells x 2,048 episodes) as 64
# deterministic shards, run one after another on this machine; each finished shard lands in
# results/full_scale/shard_II_of_64.json (written atomically), and shards already there are
# skipped, so the job resumes where it stopped. Every shard is a uniform sample of every cell
# (episode j of the grid belongs to shard j mod 64): merge any subset with
#   target/release/examples/eval_interruptions merge --json results/full_scale/merged.json \
#     --plot results/full_scale results/full_scale/shard_*_of_64.json
# The grid runs session 5's behavior transformer (assets/behavior/session5) and the distilled
# policy (assets/policy), the ones its first shards ran with, so that all 64 measure one system;
# BEHAVIOR=DIR and POLICY=DIR run others (into another OUT).
# Usage: scripts/full_scale.sh [FIRST] [LAST]   (default 0 63)
# The same shards with a mitigation, paired episode for episode with the run without it:
#   OUT=results/full_scale_gate_05 \
#   EXTRA="--gate detector --detector assets/detector/adversarial --threshold 0.5" \
#   scripts/full_scale.sh 0 3
set -euo pipefail
cd "$(dirname "$0")/.."
first=${1:-0}
last=${2:-63}
out=${OUT:-results/full_scale}
behavior=${BEHAVIOR:-assets/behavior/session5}
policy=${POLICY:-assets/policy}
read -r -a extra <<< "${EXTRA:-}"
mkdir -p "$out"
for i in $(seq "$first" "$last"); do
  file=$(printf "%s/shard_%02d_of_64.json" "$out" "$i")
  [ -f "$file" ] && continue
  echo "$(date -u +%FT%TZ) shard $i/64 starting"
  target/release/examples/eval_interruptions --distribution both --episodes-per-cell 2048 \
    --shard "$i/64" --behavior "$behavior" --policy "$policy" --json "$file" "${extra[@]}"
  echo "$(date -u +%FT%TZ) shard $i/64 done"
done
