#!/usr/bin/env bash
# The paired tables of docs/results/dtw-refit/README.md's test-seed section (run from the repo
# root, venv active): time pairing, the DTW before a52e277 (ifs's own EM, gain 0.1) and the
# product's DTW since (every method's EM), ifs on button 0-14, pull 0-14, 20-34 and both.
set -euo pipefail
R=docs/results
T=$R/dtw-refit/test
empty=$(mktemp -d)
table() { local base=$1; shift
    python $R/pull-target-variants/table.py "$empty" --baseline "time $base" \
        --rows "time $base" "own-EM ifs-dtw" "shared-EM ifs-dtw" --at "$@"; }
# button's time runs are its sweeps' (their curves unchanged since these DTW runs); pull's at the
# velocity weight 0.3 of these DTW runs, kept in velocity-weight/ (w03: 0-14 and 20-34) since
# pull's sweeps were run again at 0.1, and the 20-34 DTW before in pull-seeds-20-34/w03/
echo "## button, seeds 0-14"
table ifs-time 7 10 15 --runs time=$R/button/runs time=$R/button-seeds-5-14/runs \
    own-EM=$R/dtw-min-gain/sweeps/button/runs own-EM=$R/dtw-min-gain/sweeps/button-seeds-5-14/runs \
    shared-EM=$T/button/runs
echo; echo "## pull, seeds 0-14"
table w03 7 10 15 20 --runs time=$R/velocity-weight/test \
    own-EM=$R/dtw-min-gain/sweeps/pull/runs own-EM=$R/dtw-min-gain/sweeps/pull-seeds-5-14/runs \
    shared-EM=$T/pull/runs
echo; echo "## pull, seeds 20-34"
table w03 7 10 15 20 --runs time=$R/velocity-weight/test-20-34 own-EM=$R/pull-seeds-20-34/w03/runs \
    shared-EM=$T/pull-seeds-20-34/runs
echo; echo "## pull, seeds 0-14 and 20-34"
table w03 7 10 15 20 --runs time=$R/velocity-weight/test time=$R/velocity-weight/test-20-34 \
    own-EM=$R/dtw-min-gain/sweeps/pull/runs own-EM=$R/dtw-min-gain/sweeps/pull-seeds-5-14/runs \
    own-EM=$R/pull-seeds-20-34/w03/runs shared-EM=$T/pull/runs shared-EM=$T/pull-seeds-20-34/runs
rm -rf "$empty"
