#!/bin/bash
# fig7-trpo-hw against fig7-trpo (see scripts/compare-keep-series.sh).
exec "$(dirname "$0")/../../../../../scripts/compare-keep-series.sh" fig7-trpo fig7-trpo-hw
