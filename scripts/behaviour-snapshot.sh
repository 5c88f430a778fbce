#!/usr/bin/env bash
# Record what a refactor must not change, so that two trees can be compared byte for byte:
#   scripts/behaviour-snapshot.sh BIN OUTDIR     (run from the crate root)
#   diff -r OUTDIR_before OUTDIR_after
# It re-records the golden traces, runs `host run --json` and `epp synthetic --json` (and the flux sweep),
# and trains a 14-epoch Hopper-v5 DDPG run with ideal and with hw: masks; the WallSeconds column
# of progress.csv is dropped, since it is the only column that depends on the machine's load.
set -euo pipefail
BIN=${1:?usage: behaviour-snapshot.sh BIN OUTDIR}
OUT=${2:?usage: behaviour-snapshot.sh BIN OUTDIR}
mkdir -p "$OUT/traces"
while read -r name args; do
  # shellcheck disable=SC2086
  "$BIN" masks record $args --bits 32768 --seed 1 -o "$OUT/traces/$name.psmask" >/dev/null
done <<'LIST'
ideal-p0.5-seed1 --ideal --keep 0.5
ideal-p0.8-l32-seed1 --ideal --keep 0.8 --lanes 32
pcmos-sa1100-seed1 --hw hw-models/pcmos-sa1100.json
pcmos-sa1100-nonideal-seed1 --hw hw-models/pcmos-sa1100-nonideal.json
pcmos-modern-seed1 --hw hw-models/pcmos-modern.json
cmos-lfsr-seed1 --hw hw-models/cmos-lfsr.json
software-baseline-seed1 --hw hw-models/software-baseline.json
LIST
for f in traces/*.psmask; do cmp "$f" "$OUT/traces/$(basename "$f")"; done
"$BIN" host run --hw hw-models/pcmos-sa1100.json --layers 17,32,32,6 --keep 0.8 --dropout-at input \
  --forwards 10000 --masks hw --json > "$OUT/host-run.json"
# Binaries from before `epp` had subcommands take the synthetic workload as plain `epp`.
EPP="epp synthetic"
"$BIN" epp synthetic --help >/dev/null 2>&1 || EPP="epp"
HW="--hw hw-models/software-baseline.json --hw hw-models/cmos-lfsr.json --hw hw-models/pcmos-sa1100.json --hw hw-models/pcmos-modern.json"
# shellcheck disable=SC2086
"$BIN" $EPP $HW --json > "$OUT/epp.json"
# shellcheck disable=SC2086
"$BIN" $EPP --sweep-flux $HW --out "$OUT/sweep" >/dev/null
rm -f "$OUT/sweep/config.json"  # holds the output path
for m in ideal hw:hw-models/pcmos-sa1100.json; do
  tag=${m%%:*}
  "$BIN" train --algo ddpg --env Hopper-v5 --epochs 14 --seed 1 --keep 0.8 --dropout-at input \
    --masks "$m" --host fixed --hw hw-models/pcmos-sa1100.json --plain --out "$OUT/train-$tag" >/dev/null
  python3 - "$OUT/train-$tag/progress.csv" > "$OUT/progress-$tag.csv" <<'PY'
import csv, sys
rows = list(csv.reader(open(sys.argv[1])))
drop = rows[0].index("WallSeconds")
for r in rows:
    print(",".join(v for i, v in enumerate(r) if i != drop))
PY
  rm -rf "$OUT/train-$tag"
done
echo "snapshot written to $OUT"
