#!/usr/bin/env bash
# Prints the numbers that a change of structure must not move: for every OCP example file
# the status, cost, final time, mesh nodes and homotopy steps of `pontryagin solve`, and for
# the BVP examples and benchmarks the status, nodes, Newton iterations and error.
# Usage: bench/results_table.sh [--fast] > table.txt   (--fast skips the constrained
# two-link and ABB files, which take minutes). Compare two outputs with diff.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin pontryagin --example bvp_bench
bin=target/release/pontryagin
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
slow='two_link_tocp_constrained|two_link_tocp_b_constrained|abb_irb6400_constrained'
for f in examples/*.toml; do
    name=$(basename "$f" .toml)
    if [ "${1:-}" = "--fast" ] && [[ "$name" =~ ^($slow)$ ]]; then continue; fi
    if grep -q '^\[bvp\]' "$f"; then
        "$bin" bvp "$f" --out "$tmp/$name" >/dev/null 2>&1 || true
    else
        "$bin" solve "$f" --quiet --out "$tmp/$name" >/dev/null 2>&1 || true
    fi
    python3 - "$name" "$tmp/$name/summary.json" <<'PY'
import json, sys
name, path = sys.argv[1], sys.argv[2]
try:
    s = json.load(open(path))
except Exception as e:
    print(f"{name:32s} no summary ({e.__class__.__name__})"); sys.exit()
def g(*keys):
    for k in keys:
        if k in s and s[k] is not None:
            return s[k]
    return None
def fmt(v):
    return f"{v:.12g}" if isinstance(v, float) else str(v)
fields = [("status", g("status")), ("cost", g("cost")), ("tf", g("final_time", "tf")),
          ("nodes", g("mesh_nodes", "nodes")), ("steps", g("homotopy_steps")),
          ("newton", g("newton_iterations"))]
print(f"{name:32s} " + " ".join(f"{k}={fmt(v)}" for k, v in fields if v is not None))
PY
done
for p in shock bratu_lower bratu_upper chain20 dense20 sturm periodic; do
    target/release/examples/bvp_bench "$p" 1e-3 0 | python3 -c '
import json, sys
s = json.loads(sys.stdin.read())
print("bvp_bench {:22s} status={} nodes={} newton={} max_error={:.6e} p={}".format(
    s["problem"], s["status"], s["nodes"], s["newton_iterations"], s["max_error"], s["p"]))'
done
