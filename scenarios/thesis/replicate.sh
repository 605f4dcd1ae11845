#!/bin/sh
# Thesis replication (CMU-RI-TR-17-45, section 5): both experiments x settings 1-3 x 10 repetitions,
# with sharing and the sharing-off baseline on the same seeds (120 runs), then one report beside them.
#   scenarios/thesis/replicate.sh [OUT]          (default runs/thesis; WORKERS=2, DESIM=.venv/bin/desim)
# A sweep run again skips its complete runs, so an interrupted replication resumes where it stopped.
set -e
out=${1:-runs/thesis}
desim=${DESIM:-.venv/bin/desim}
for sweep in scenarios/thesis/sweeps/*.toml; do
    "$desim" sweep "$sweep" --out "$out/$(basename "$sweep" .toml)" --workers "${WORKERS:-2}"
done
"$desim" report "$out"
