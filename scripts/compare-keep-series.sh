#!/bin/bash
# Compare a series of a keep-rate grid (hardware masks, another dropout position) with the
# ideal-mask grid it varies:
#   scripts/compare-keep-series.sh IDEAL_GRID SERIES_GRID [KEEP…]      (run from anywhere)
# Prints every series setting against the ideal grid's keep 1.0 (no dropout) runs, writes
# their curves to docs/experiments/runs/SERIES_GRID/report/curves_epoch.svg (or
# curves_epoch_$SERIES_FILTER.svg), then each keep rate's series runs against its ideal runs.
# Grids are folders under docs/experiments/runs/ whose runs.csv has a `keep` column.
# SERIES_LABEL names the series (default hw); SERIES_FILTER=AXIS=VALUE keeps only the series
# grid's runs with that value (e.g. algo=ddpg).
set -euo pipefail
cd "$(dirname "$0")/.."  # the crate root
ideal=$1; series=$2; shift 2
keeps=("$@")
[ $# -eq 0 ] && keeps=(0.6 0.7 0.8 0.9)
PSOC=${PSOC:-./target/release/psoc}
label=${SERIES_LABEL:-hw}
filter=${SERIES_FILTER:-}
R=docs/experiments/runs
dirs() { # grid keep [AXIS=VALUE] -> comma-separated run folders
  awk -F, -v k="$2" -v f="${3:-}" -v d="$R/$1/runs" '
    NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; split(f, fv, "="); next }
    $col["keep"] == k && (f == "" || $col[fv[1]] == fv[2]) {
      printf "%s%s/%s", (n++ ? "," : ""), d, substr($2, 6) }' "$R/$1/runs.csv"
}
svg=$R/$series/report/curves_epoch${filter:+_$filter}.svg
mkdir -p "$(dirname "$svg")"
args=("none=$(dirs "$ideal" 1.0)")
for k in "${keeps[@]}"; do args+=("$label-$k=$(dirs "$series" "$k" "$filter")"); done
$PSOC train compare "${args[@]}" --svg "$svg"
for k in "${keeps[@]}"; do
  $PSOC train compare "ideal-$k=$(dirs "$ideal" "$k")" "$label-$k=$(dirs "$series" "$k" "$filter")" \
    | grep "^| \(ideal\|$label\)"
done
