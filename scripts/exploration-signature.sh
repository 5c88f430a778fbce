#!/usr/bin/env bash
# The exploration signature of every mask source of the DDPG tolerance study
# (docs/EXPLORATION.md): on the policy of the ideal setting's run of each seed in SEEDS
# (results/tolerance-ddpg/runs.csv), `psoc explore` measures Δa = masked − clean
# actions on the clean policy's states for a second ideal stream (the null check), the clean
# pcmos-sa1100 array and every non-ideality level of docs/experiments/hw/tolerance/, each tested
# against ideal masks and for its own temporal correlation. Output:
# results/tolerance-ddpg/exploration/seed-S/.
#
# With GEOMETRY=1 (the default) it then trains a short DDPG run of Pendulum-v1 (no MuJoCo) with
# dropout at hidden1 (32 mask bits a step: one whole word of the 32-lane array, so each unit
# reads its own lane at consecutive steps) and measures the same sources on it:
# exploration/geometry-pendulum-hidden1/ (the run's config.json, policy.json, progress.csv
# beside the result; its checkpoint is not kept).
#
#   scripts/exploration-signature.sh                 # seeds 1 2 3, N = 50,000, B = 1999
#   SEEDS=1 STEPS=20000 GEOMETRY=0 scripts/exploration-signature.sh
#   SEEDS= scripts/exploration-signature.sh           # the geometry run only
#   PSOC=/path/to/psoc scripts/exploration-signature.sh
set -euo pipefail
cd "$(dirname "$0")/.."

PSOC=${PSOC:-target/release/psoc}
RUNS=results/tolerance-ddpg
# The grid is committed packed (docs/sweeps.md, "The results store"); psoc explore reads a run's
# policy.json from its folder, so the folders come back first (`psoc sweep pack $RUNS` after).
if [ -f "$RUNS/pack.zst" ]; then
    "$PSOC" sweep unpack "$RUNS"
fi
OUT=${OUT:-$RUNS/exploration}
STEPS=${STEPS:-50000}
PERMUTATIONS=${PERMUTATIONS:-1999}
SEEDS=${SEEDS-"1 2 3"}
GEOMETRY=${GEOMETRY:-1}

masks=(--masks ideal --masks hw:hw-models/pcmos-sa1100.json)
for level in corr-25mhz corr-10mhz corr-5mhz corr-2mhz common-0.05 common-0.1 common-0.2 common-0.4 \
    offset-17mv offset-50mv offset-100mv; do
    masks+=(--masks "hw:docs/experiments/hw/tolerance/sa1100-$level.json")
done

for seed in $SEEDS; do
    folder=$(awk -F, -v s="$seed" '$3 == "ideal" && $4 == s { print $2 }' "$RUNS/runs.csv")
    if [ -z "$folder" ]; then
        echo "no ideal run of seed $seed in $RUNS/runs.csv" >&2
        exit 2
    fi
    echo "seed $seed: $RUNS/$folder" >&2
    start=$(date +%s)
    "$PSOC" explore "$RUNS/$folder" "${masks[@]}" --steps "$STEPS" --permutations "$PERMUTATIONS" \
        --seed 1 --out "$OUT/seed-$seed" > /dev/null
    echo "seed $seed: $(( $(date +%s) - start )) s wall" >&2
done

if [ "$GEOMETRY" = 1 ]; then
    geo=$OUT/geometry-pendulum-hidden1
    if [ ! -f "$geo/run/policy.json" ]; then
        rm -rf "$geo/run"
        "$PSOC" train --algo ddpg --env Pendulum-v1 --seed 1 --epochs 10 --keep 0.8 --dropout-at hidden1 \
            --host float --min-pool-size 1000 --eval-samples 1000 --plain --out "$geo/run"
        rm -f "$geo/run/checkpoint.bin"
    fi
    start=$(date +%s)
    "$PSOC" explore "$geo/run" "${masks[@]}" --steps "$STEPS" --permutations "$PERMUTATIONS" --seed 1 \
        --out "$geo" > /dev/null
    echo "geometry: $(( $(date +%s) - start )) s wall" >&2
fi
