#!/usr/bin/env bash
# Creates benches/peers/.venv with the pinned peers and runs the comparison.
#   benches/peers/run.sh            # B = 10000
#   benches/peers/run.sh --quick    # B = 256
# Any argument goes to compare.py (see `compare.py --help`). syncsweep is looked for at
# $SYNCSWEEP_BIN, then $CARGO_TARGET_DIR/release/syncsweep, then target/release/syncsweep of this
# checkout; build it first with `cargo build --release` (its rows are skipped if it is missing).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"
python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    "$python" -m venv .venv
    .venv/bin/python -m pip install -q --upgrade pip
fi
.venv/bin/python -m pip install -q -r requirements.txt
mkdir -p results
stamp="$(date +%Y%m%d-%H%M%S)"
.venv/bin/python compare.py --json "results/peers-$stamp.json" "$@" 2>&1 | tee "results/peers-$stamp.txt"
exit "${PIPESTATUS[0]}"
