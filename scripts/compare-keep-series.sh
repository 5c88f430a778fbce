#!/bin/bash
# Compare a hardware-mask series of a keep-rate grid with its ideal-mask grid:
#   scripts/compare-keep-series.sh IDEAL_GRID HW_GRID [KEEP…]      (run from anywhere)
# Prints every hardware setting against the ideal grid's keep 1.0 (no dropout) runs, writes
# their curves to docs/experiments/runs/HW_GRID/report/curves_epoch.svg, then each keep rate's
# hardware runs against its ideal runs. Grids are folders under docs/experiments/runs/ whose
# runs.csv has columns index,folder,keep,seed.
set -euo pipefail
cd "$(dirname "$0")/.."  # the crate root
ideal=$1; hw=$2; shift 2
keeps=("$@")
[ $# -eq 0 ] && keeps=(0.6 0.7 0.8 0.9)
PSOC=${PSOC:-./target/release/psoc}
R=docs/experiments/runs
dirs() { # grid keep -> comma-separated run folders
  awk -F, -v k=$2 -v d=$R/$1/runs 'NR>1 && $3==k {printf "%s%s/%s", (n++?",":""), d, substr($2,6)}' $R/$1/runs.csv
}
args=(--compare "none=$(dirs $ideal 1.0)")
for k in "${keeps[@]}"; do args+=(--compare "hw-$k=$(dirs $hw $k)"); done
$PSOC train "${args[@]}" --svg $R/$hw/report/curves_epoch.svg
for k in "${keeps[@]}"; do
  $PSOC train --compare "ideal-$k=$(dirs $ideal $k)" --compare "hw-$k=$(dirs $hw $k)" | grep "^| \(ideal\|hw\)"
done
