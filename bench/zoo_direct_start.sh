#!/usr/bin/env bash
# The direct start on the problem zoo: every examples/zoo/*.toml solved twice with the
# IPOPT build, `solve --init zero` (the designed continuation alone) and
# `solve --init direct` (a 50-interval Hermite-Simpson NLP by IPOPT, then the indirect
# solve from its states and costates), one table row per problem: status, J, wall time
# (the direct stage included), continuation steps, and the warm-start path.
#
# Usage:  bench/zoo_direct_start.sh [OUTDIR]   (default /tmp/zoo_direct; builds with
#         --features ipopt into ${CARGO_TARGET_DIR:-target})
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-/tmp/zoo_direct}
mkdir -p "$out"
cargo build --release --features ipopt --bin pontryagin >&2 || exit 2
bin=${CARGO_TARGET_DIR:-target}/release/pontryagin
for f in examples/zoo/*.toml; do
    n=$(basename "$f" .toml)
    for init in zero direct; do
        timeout 300 "$bin" solve "$f" --quiet --init "$init" --out "$out/$n.$init" > /dev/null 2>&1
    done
done
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
def row(n, init):
    try:
        s = json.load(open(f"{out}/{n}.{init}/summary.json"))
    except (OSError, ValueError):
        return None
    return s
print("| problem | zero: status | J | wall (s) | steps | direct: status | J | wall (s) | direct stage (s) | path |")
print("|---|---|---|---|---|---|---|---|---|---|")
for f in sorted(os.listdir("examples/zoo")):
    if not f.endswith(".toml"):
        continue
    n = f[:-5]
    z, d = row(n, "zero"), row(n, "direct")
    def cells(s, direct):
        if s is None:
            return ["(none)", "", "", ""] if not direct else ["(none)", "", "", "", ""]
        c = [s["status"], f"{s['cost']:.10g}", f"{s['wall_time_s']:.2f}"]
        if not direct:
            return c + [str(s.get("homotopy_steps", ""))]
        w = s.get("warm_start") or {}
        st = w.get("stage") or {}
        return c + [f"{st.get('wall_time_s', float('nan')):.2f}", w.get("path", "")]
    print("| " + " | ".join([n] + cells(z, False) + cells(d, True)) + " |")
PY
