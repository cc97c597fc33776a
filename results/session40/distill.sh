#!/usr/bin/env bash
# Session 40: the default ensemble (ensemble39) distilled as one encoder, with broad verbs.
# Extra arguments go to distill_instructions; OUT, BROAD, EPOCHS, LR, SEED, PARALLEL (parallel
# compositions) and PROBE (the program probe's weight) in the environment override the defaults.
set -euo pipefail
cd "$(dirname "$0")/../.."
./target/release/examples/distill_instructions \
  --behavior assets/behavior/ensemble39 --out "${OUT:-runs/vocab40}" \
  --compositions 3000 --parallel-compositions "${PARALLEL:-600}" --wordings 8 --broad-wordings "${BROAD:-6}" \
  --anchors 4000 --single-gerunds 0.5 --own-repeats 8 --epochs "${EPOCHS:-8}" \
  --learning-rate "${LR:-3e-4}" --probe-weight "${PROBE:-1.0}" --embedding-cache runs/cache40.bin \
  --seed "${SEED:-40}" --order-aware-pooling "$@"
