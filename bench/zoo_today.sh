#!/usr/bin/env bash
# Solve every examples/zoo/*.toml with default settings (no flags, no schedule) and print
# one table row per problem: status, value, relative error against the reference of
# bench/reference/zoo_reference.json (or the value quoted in examples/zoo/README.md for
# the problems referenced elsewhere), wall time, and the failure reason.
#
# Usage:  bench/zoo_today.sh [OUTDIR]     (default /tmp/zoo; needs target/release/pontryagin)
set -uo pipefail
cd "$(dirname "$0")/.."
out=${1:-/tmp/zoo}
mkdir -p "$out"
bin=target/release/pontryagin
[ -x "$bin" ] || { echo "build first: cargo build --release --bin pontryagin" >&2; exit 2; }
for f in examples/zoo/*.toml; do
    n=$(basename "$f" .toml)
    "$bin" check "$f" > /dev/null || { echo "$n: check failed" >&2; continue; }
    s=$(date +%s.%N)
    timeout 300 "$bin" solve "$f" --quiet --out "$out/$n" > "$out/$n.stdout" 2> "$out/$n.stderr"
    echo "$? $(echo "$(date +%s.%N) - $s" | bc)" > "$out/$n.rc"
done
python3 - "$out" <<'PY'
import json, os, re, sys
out = sys.argv[1]
ref = json.load(open("bench/reference/zoo_reference.json"))
# references that are not in zoo_reference.json (examples/zoo/README.md gives the sources)
other = {
    "one_link_plain": (2.1212368823307584, "direct, direct_reference.json `one_link_fda` (+-4.5e-10)"),
    "van_der_pol_plain": (2.9538783579199954, "direct, direct_reference.json `van_der_pol_fda` (+-2.1e-10)"),
    "two_link_tocp_plain": (1.254467323, "direct, docs/robots.md (N = 800, +-1e-6)"),
    "two_link_tocp_constrained_plain": (1.327282785, "direct, docs/robots.md (N = 800, +-1e-6)"),
    "lotka_volterra_fishing": (1.34408, "literature: Sager 2005/2012, relaxed (6 digits)"),
}
print("| problem | reference (source) | J_ref | status today | J today | rel. error | wall (s) | reason |")
print("|---|---|---|---|---|---|---|---|")
for f in sorted(os.listdir("examples/zoo")):
    if not f.endswith(".toml"):
        continue
    n = f[:-5]
    if n in ref and "analytic" in ref[n]:
        r, src = ref[n]["analytic"], f"analytic: {ref[n]['analytic_formula']}"
    elif n in ref:
        r, src = ref[n]["value"], f"direct, zoo_reference.py (+-{ref[n]['error_estimate']:.1e})"
    else:
        r, src = other[n]
    rc, wall = open(f"{out}/{n}.rc").read().split()
    try:
        s = json.load(open(f"{out}/{n}/summary.json"))
        status, J = s["status"], s["cost"]
    except (OSError, ValueError, KeyError):
        status, J = ("timeout" if rc == "124" else "no summary"), None
    err = abs(J - r) / max(1.0, abs(r)) if (J is not None and r is not None) else None
    err_text = open(f"{out}/{n}.stderr").read()
    m = re.search(r"ended with ([a-z_]+): ([^(]*)", err_text)
    # a designed continuation whose first solve failed writes no summary, only this line
    m0 = re.search(r"no continuation step converged: (.*)", err_text)
    reason = f"{m.group(1)}: {m.group(2).strip()}" if m and status != "converged" else ""
    if not reason and m0 and status != "converged":
        reason = m0.group(1).strip().replace("|", "/")
    print(f"| {n} | {src} | {r:.10g} | {status} | {'' if J is None else f'{J:.10g}'} | "
          f"{'' if err is None else f'{err:.1e}'} | {float(wall):.2f} | {reason} |")
PY
