#!/usr/bin/env bash
# Run every committed sweep again from empty skill caches, at the current code (run from the
# repo root, venv active): button's and pull's in two chains side by side, then the seeds 0-14
# reports rebuilt from their runs. About an hour on the faster 2-core machine, about three and
# a half on the slower one (measured there on 2026-12-17: 3 h 25 min; docs/results/README.md:
# "Latest sweeps"). Logs go to LOGS
# (default runs/rerun-logs); afterwards `python -m common.evaluation.compare OLD NEW` tells
# which curves changed, and the README's figures are read off the new reports.
# RESUME=1 keeps the skill cache of an interrupted rerun: finished runs (their config.json
# matches) and cached skills are reused, so a rerun can be finished over several sittings.
# CHAINS=pull (or button) runs one experiment's sweeps only, after a change of its code path.
set -euo pipefail
LOGS=${LOGS:-runs/rerun-logs}
CACHE=${CACHE:-runs/rerun-cache}
CHAINS=${CHAINS:-button pull}
for chain in $CHAINS; do
    case $chain in button|pull) ;; *) echo "unknown chain $chain (button, pull)" >&2; exit 2;; esac
done
if [ "${RESUME:-0}" != 1 ]; then
    for chain in $CHAINS; do rm -rf "$CACHE/$chain" "$CACHE/${chain}_more"; done
fi
mkdir -p "$LOGS"
ev() { python -m common.evaluation "$@"; }
# a report folder's run folders into its runs.jsonl (what is committed; policies.npz stays)
tab() { python -m common.evaluation.table "$1" --remove-runs; }
ALL="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14"
MORE="5 6 7 8 9 10 11 12 13 14"

button() {
    ev --experiment button --ablation --seeds 0 1 2 3 4 --cache "$CACHE/button"
    tab docs/results/button
    ev --experiment button --methods ifs cca --alignments time dtw --seeds $MORE \
        --out docs/results/button-seeds-5-14 --cache "$CACHE/button_more"
    tab docs/results/button-seeds-5-14
    ev --experiment button --methods none --seeds 0 1 2 3 4 --iterations 75 \
        --out docs/results/button-none-75 --cache "$CACHE/button"
    tab docs/results/button-none-75
}

pull() {
    ev --experiment pull --seeds 0 1 2 3 4 --cache "$CACHE/pull"
    tab docs/results/pull
    ev --experiment pull --methods ifs cca --alignments time dtw --seeds $MORE \
        --out docs/results/pull-seeds-5-14 --cache "$CACHE/pull_more"
    tab docs/results/pull-seeds-5-14
    ev --experiment pull --methods ifs --alignments time --embedding-members 1 --seeds $ALL \
        --out docs/results/pull-members-1 --cache "$CACHE/pull"
    tab docs/results/pull-members-1
    ev --experiment pull --methods none --seeds 0 1 2 3 4 --iterations 75 \
        --out docs/results/pull-none-75 --cache "$CACHE/pull"
    tab docs/results/pull-none-75
}

# seeds 0-14 of ifs and CCA, time and DTW: the runs of <experiment>/ and <experiment>-seeds-5-14/
# in one table, reported without running anything (the fingerprints match)
combined() {
    local name=$1 tmp
    tmp=$(mktemp -d)
    python - "$name" "$tmp/$name" <<'PY'
import sys
from pathlib import Path

from common.evaluation.table import rows_under, write_table

name, out = sys.argv[1], Path(sys.argv[2])
curves = {"ifs-time", "ifs-dtw", "cca-time", "cca-dtw"}
rows = [r for folder in (name, f"{name}-seeds-5-14")
        for r in rows_under(Path("docs/results") / folder)
        if r["run"].startswith("runs/") and r["run"].split("/")[1] in curves]
write_table(out, rows)
PY
    ev --experiment "$name" --methods ifs cca --alignments time dtw --seeds $ALL \
        --out "$tmp/$name" --cache "$tmp/cache_$name" --report-only
    cp "$tmp/$name"/{table.csv,figure_time.png,figure_dtw.png} \
        "docs/results/$name-seeds-5-14/combined-0-14/"
    # its strips would be seed 0's of the first folder again: the section is left out
    python - "$tmp/$name/report.md" "docs/results/$name-seeds-5-14/combined-0-14/report.md" <<'PY'
import sys
text = open(sys.argv[1]).read()
head, sep, tail = text.partition("## Episodes before and after transfer")
rest = tail.split("\n## ", 1)
open(sys.argv[2], "w").write(head + ("## " + rest[1] if sep and len(rest) > 1 else ""))
PY
    rm -rf "$tmp"
}

pids=()
for chain in $CHAINS; do
    "$chain" >> "$LOGS/$chain.log" 2>&1 &
    pids+=($!)
done
for pid in "${pids[@]}"; do wait "$pid"; done
for chain in $CHAINS; do combined "$chain" > "$LOGS/combined-$chain.log" 2>&1; done
echo "done: logs in $LOGS"
