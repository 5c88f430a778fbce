#!/bin/bash
# fig7-ddpg-hw against fig7-ddpg (see scripts/compare-keep-series.sh).
exec "$(dirname "$0")/../../../../../scripts/compare-keep-series.sh" fig7-ddpg fig7-ddpg-hw
