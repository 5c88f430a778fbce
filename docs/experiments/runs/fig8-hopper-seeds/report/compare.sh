#!/bin/bash
# Figure 8 on Hopper at 20 seeds: input dropout (fig8 seeds 1-5 + fig8-hopper-seeds 6-20)
# against no dropout (fig8 seeds 1-5 + fig7-ddpg-seeds' keep 1.0, seeds 6-20: the same settings).
cd "$(dirname "$0")/../../../../.."  # the crate root
PSOC=${PSOC:-./target/release/psoc}
R=docs/experiments/runs
list() { local out=""; for f in "$@"; do out="$out${out:+,}$f"; done; echo "$out"; }
input=$(list $R/fig8/runs/000{5,6,7,8,9} $R/fig8-hopper-seeds/runs/00{00,01,02,03,04,05,06,07,08,09,10,11,12,13,14})
none=$(list $R/fig8/runs/000{0,1,2,3,4} $R/fig7-ddpg-seeds/runs/00{15,16,17,18,19,20,21,22,23,24,25,26,27,28,29})
$PSOC train --compare "none=$none" --compare "input=$input" --svg $R/fig8-hopper-seeds/report/curves_epoch.svg
