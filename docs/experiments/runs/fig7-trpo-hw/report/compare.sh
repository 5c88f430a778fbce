#!/bin/bash
# fig7-trpo-hw against fig7-trpo: per keep, hw vs ideal; and all hw settings against no dropout
cd "$(dirname "$0")/../../../../.."  # the crate root
I=docs/experiments/runs/fig7-trpo/runs; H=docs/experiments/runs/fig7-trpo-hw/runs
dirs() { # grid runs.csv keep -> comma list
  awk -F, -v k=$3 -v d=$1 'NR>1 && $3==k {printf "%s%s/%s", (n++?",":""), d, substr($2,6)}' $2
}
args=(--compare "none=$(dirs $I docs/experiments/runs/fig7-trpo/runs.csv 1.0)")
for k in 0.6 0.7 0.8 0.9; do
  args+=(--compare "hw-$k=$(dirs $H docs/experiments/runs/fig7-trpo-hw/runs.csv $k)")
done
PSOC=${PSOC:-./target/release/psoc}
$PSOC train "${args[@]}" --svg docs/experiments/runs/fig7-trpo-hw/report/curves_epoch.svg
for k in 0.6 0.7 0.8 0.9; do
  $PSOC train --compare "ideal-$k=$(dirs $I docs/experiments/runs/fig7-trpo/runs.csv $k)" --compare "hw-$k=$(dirs $H docs/experiments/runs/fig7-trpo-hw/runs.csv $k)" | grep "^| \(ideal\|hw\)"
done
