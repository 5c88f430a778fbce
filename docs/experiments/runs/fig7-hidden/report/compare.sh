#!/bin/bash
# fig7-hidden against fig7-ddpg and fig7-trpo: each keep rate at hidden1 against no dropout
# and against the same keep rate at the input (see scripts/compare-keep-series.sh).
s="$(dirname "$0")/../../../../../scripts/compare-keep-series.sh"
echo "## DDPG"
SERIES_LABEL=hidden1 SERIES_FILTER=algo=ddpg "$s" fig7-ddpg fig7-hidden 0.5 0.6 0.7 0.8 0.9
echo "## TRPO"
SERIES_LABEL=hidden1 SERIES_FILTER=algo=trpo "$s" fig7-trpo fig7-hidden 0.5 0.6 0.7 0.8 0.9
