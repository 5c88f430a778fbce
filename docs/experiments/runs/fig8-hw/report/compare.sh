#!/bin/bash
# fig8-hw against fig8: per task and position, hardware masks vs ideal masks, and every
# hardware setting against no dropout (fig8's `none` runs).
cd "$(dirname "$0")/../../../../.."  # the crate root
I=docs/experiments/runs/fig8; H=docs/experiments/runs/fig8-hw
PSOC=${PSOC:-./target/release/psoc}
dirs() { # grid-folder env position -> comma list of run folders
  awk -F, -v e=$2 -v p=$3 -v d=$1/runs 'NR>1 && $3==e && $4==p {printf "%s%s/%s", (n++?",":""), d, substr($2,6)}' $1/runs.csv
}
for env in Hopper-v5 HalfCheetah-v5; do
  echo "## $env"
  args=(--compare "none=$(dirs $I $env none)")
  for pos in input hidden1 hidden2; do args+=(--compare "hw-$pos=$(dirs $H $env $pos)"); done
  $PSOC train "${args[@]}" --svg $H/report/curves_$env.svg | grep "^|"
  for pos in input hidden1 hidden2; do
    $PSOC train --compare "ideal-$pos=$(dirs $I $env $pos)" --compare "hw-$pos=$(dirs $H $env $pos)" | grep "^| \(ideal\|hw\)"
  done
done
