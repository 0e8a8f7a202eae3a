#!/usr/bin/env bash
# Writes the outputs of one syncsweep binary into a folder, in a form two builds can be
# compared by (`diff -r`): every sweep of sweeps/ to CSV and to Parquet, shards of
# sweeps/topology.toml merged (CSV and Parquet inputs and outputs), a run killed with
# kill -9 and resumed, and the search sweeps/tune_robust.toml to CSV and Parquet. A CSV's
# `# run` lines (start time, command line) are left out; a Parquet file is written out by
# pyarrow as its identity line, its count of run records, its schema and its rows. The commit
# in identity lines is left out too (the builds compared differ in it by design).
#
#   scripts/outputs.sh BIN DIR [PYTHON]     # PYTHON: an interpreter with pyarrow (and, to
#                                           # compare the Python package's tables, syncsweep)
#   diff -r before/ after/
set -euo pipefail
bin=$(realpath "$1")
dir=$2
py=${3:-python3}
cd "$(dirname "$0")/.."
mkdir -p "$dir"
dir=$(realpath "$dir")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

strip() { grep -v '^# run ' "$1" | sed -E 's/ commit=[^ ]+/ commit=-/' > "$2"; }
dump_parquet() {
  "$py" - "$1" "$2" <<'EOF'
import re, sys, pyarrow.parquet as pq
t = pq.read_table(sys.argv[1])
meta = t.schema.metadata or {}
with open(sys.argv[2], "w") as f:
    f.write(re.sub(r" commit=\S+", " commit=-", meta.get(b"syncsweep.tag", b"").decode()) + "\n")
    runs = [r for r in meta.get(b"syncsweep.runs", b"").decode().splitlines() if r.strip()]
    f.write(f"run records: {len(runs)}\n")
    for field in t.schema:
        f.write(f"{field.name}: {field.type}\n")
    for row in t.to_pylist():
        f.write(repr(list(row.values())) + "\n")
EOF
}

for s in sweeps/*.toml; do
  name=$(basename "$s" .toml)
  grep -q '^\[optimize\]' "$s" && continue
  "$bin" run "$s" -o "$work/$name.csv" --engine cpu -q 2>/dev/null
  strip "$work/$name.csv" "$dir/$name.csv"
  "$bin" run "$s" -o "$work/$name.parquet" --engine cpu -q 2>/dev/null
  dump_parquet "$work/$name.parquet" "$dir/$name.parquet.txt"
done

# Shards: CSV and Parquet inputs, merged into either format.
for k in 0 1 2 3; do
  ext=csv; [ $((k % 2)) -eq 1 ] && ext=parquet
  "$bin" run sweeps/topology.toml -o "$work/part$k.$ext" --shard "$k/4" --engine cpu -q 2>/dev/null
done
"$bin" merge "$work"/part*.* -o "$work/merged.csv" 2>/dev/null
strip "$work/merged.csv" "$dir/merged.csv"
"$bin" merge "$work"/part*.* -o "$work/merged.parquet" 2>/dev/null
dump_parquet "$work/merged.parquet" "$dir/merged.parquet.txt"
"$bin" merge "$work/part0.csv" "$work/part3.parquet" -o "$work/gaps.csv" --allow-gaps 2>/dev/null
strip "$work/gaps.csv" "$dir/gaps.csv"

# Killed once rows are on disk, then resumed: the rows of an uninterrupted run.
for ext in csv parquet; do
  kept="$work/killed.$ext"; [ "$ext" = parquet ] && kept="$work/killed.parquet.partial.rows"
  "$bin" run benches/sweeps/rows_100k.toml -o "$work/killed.$ext" --engine cpu -q 2>/dev/null &
  pid=$!
  while kill -0 "$pid" 2>/dev/null && [ "$(stat -c %s "$kept" 2>/dev/null || echo 0)" -lt 1000000 ]; do
    sleep 0.02
  done
  kill -9 "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  [ -e "$kept" ] || { echo "outputs: the $ext run ended before it could be killed" >&2; exit 1; }
  "$bin" run benches/sweeps/rows_100k.toml -o "$work/killed.$ext" --engine cpu -q --resume 2>/dev/null
done
strip "$work/killed.csv" "$dir/killed.csv"
dump_parquet "$work/killed.parquet" "$dir/killed.parquet.txt"

# A search, to either format.
"$bin" optimize sweeps/tune_robust.toml -o "$work/tune.csv" --engine cpu -q --best "$work/best.toml" 2>"$dir/tune.stderr" ||
  { cat "$dir/tune.stderr"; exit 1; }
grep -v -E "^(summary|cpu:|engine|best:)" "$dir/tune.stderr" > "$dir/tune.best" || true
rm "$dir/tune.stderr"
strip "$work/tune.csv" "$dir/tune.csv"
cp "$work/best.toml" "$dir/best.toml"
"$bin" optimize sweeps/tune_robust.toml -o "$work/tune.parquet" --engine cpu -q 2>/dev/null
dump_parquet "$work/tune.parquet" "$dir/tune.parquet.txt"

# The Python package's tables, where the interpreter has it.
if "$py" -c "import syncsweep" 2>/dev/null; then
  "$py" scripts/python_outputs.py "$dir" >/dev/null
fi
echo "outputs: $(find "$dir" -maxdepth 1 -type f | wc -l) files in $dir"
