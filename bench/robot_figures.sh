#!/usr/bin/env bash
# The paper's robot figures as SVG (and PNG if rsvg-convert is installed), see
# docs/figures.md:
#   Fig. 16      ABB IRB 6400 (3 axes): positions, velocities (deg/s, limit 100 deg/s) and
#                torques of the unconstrained and the |w| <= 100 deg/s solution (indirect:
#                `pontryagin solve` of examples/abb_irb6400{,_constrained}.toml).
#   Figs. 12-14  two-link TOCP, cases A and B: torques, angles and velocities of the
#                unconstrained and the |q2'| <= 3 rad/s solution (direct: Hermite-Simpson +
#                IPOPT, examples/robots_direct.rs), and the indirect solutions where
#                `pontryagin solve` reaches c = 1 (overlaid on the direct ones).
#
# Usage: bench/robot_figures.sh [OUT_DIR]   (default out/figures; needs IPOPT for the
# direct two-link solutions: Debian coinor-libipopt-dev). Takes about 7 minutes after the build
# (the constrained two-link files by the FDA take 1-1.5 minutes each).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/figures}
TARGET=${CARGO_TARGET_DIR:-target}
P="$TARGET/release/pontryagin"
mkdir -p "$OUT"

cargo build --release --features ipopt --quiet

# Writes $1.png from $1.svg when rsvg-convert is available.
png() {
    if command -v rsvg-convert >/dev/null; then rsvg-convert -o "${1%.svg}.png" "$1"; fi
}

# True if the summary.json in folder $1 says the continuation converged.
converged() {
    grep -q '"status": "converged"' "$1/summary.json" 2>/dev/null
}

# A figure whose solve fails is skipped with a message; the script then exits with 1.
failed=0

# ---- Fig. 16: ABB IRB 6400, indirect -------------------------------------------------
abb_ok=1
for name in abb_irb6400 abb_irb6400_constrained; do
    "$P" solve "examples/$name.toml" --quiet --out "$OUT/$name" || true
    if ! converged "$OUT/$name"; then
        echo "$name: the indirect solve did not converge; Fig. 16 skipped" >&2
        abb_ok=0
    fi
done
# States in rad and rad/s, controls normalized (u_i = tau_i / tau_imax): shown in deg,
# deg/s and N m (tau_imax = 8000, 12000, 6000 N m, examples/abb_irb6400.toml).
[ "$abb_ok" = 1 ] || failed=1
[ "$abb_ok" = 1 ] && "$P" plot "$OUT/abb_irb6400/solution.csv" "$OUT/abb_irb6400_constrained/solution.csv" \
    --labels "unconstrained,|w| <= 100 deg/s" \
    --panels q1,q2,q3 --panels w1,w2,w3 --panels u1,u2,u3 \
    --scale t=1:s --scale q1,q2,q3=deg:deg --scale w1,w2,w3=deg:deg/s \
    --scale "u1=8000:N m" --scale "u2=12000:N m" --scale "u3=6000:N m" \
    --bounds w1,w2,w3=-100:100 --bounds u1=-8000:8000 --bounds u2=-12000:12000 --bounds u3=-6000:6000 \
    --title "ABB IRB 6400, 3 axes, effort-optimal in 0.8 s: indirect solutions (paper Fig. 16)" \
    --out "$OUT/fig16_abb.svg" && png "$OUT/fig16_abb.svg"

# ---- Figs. 12-14: two-link TOCP, direct ------------------------------------------------
cargo run --release --features ipopt --quiet --example robots_direct -- "$OUT/robots" >"$OUT/robots_direct.log"
# Torque limits 25 and 9 N m, elbow speed limit 3 rad/s (docs/robots.md, Table I, eq 63).
two_link_args=(--panels u1,u2 --panels q1,q2 --panels w1,w2
    --scale t=1:s --scale "u1,u2=1:N m" --scale q1,q2=1:rad --scale w1,w2=1:rad/s
    --bounds u1=-25:25 --bounds u2=-9:9 --bounds w2=-3:3)
for case in a b; do
    CASE=$(echo "$case" | tr a-z A-Z)
    "$P" plot "$OUT/robots/two_link_case_$case.csv" --split solution "${two_link_args[@]}" \
        --title "two-link TOCP, case $CASE: direct solutions, unconstrained and |q2'| <= 3 rad/s (paper Figs 12-14)" \
        --out "$OUT/fig12_14_two_link_case_$case.svg"
    png "$OUT/fig12_14_two_link_case_$case.svg"
done

# ---- two-link TOCP, indirect (where the continuation reaches c = 1) ---------------------
for case in a b; do
    suffix=$([ "$case" = a ] && echo "" || echo "_b")
    files=()
    labels=(direct)
    for kind in "" _constrained; do
        name="two_link_tocp${suffix}${kind}"
        "$P" solve "examples/$name.toml" --quiet --out "$OUT/indirect/$name" || true
        if converged "$OUT/indirect/$name"; then
            files+=("$OUT/indirect/$name/solution.csv")
            labels+=("indirect${kind/_/ }")
        else
            echo "$name: the indirect solve did not reach c = 1 (see $OUT/indirect/$name/summary.json)"
        fi
    done
    if [ ${#files[@]} -gt 0 ]; then
        CASE=$(echo "$case" | tr a-z A-Z)
        "$P" plot "$OUT/robots/two_link_case_$case.csv" "${files[@]}" --split solution \
            --labels "$(IFS=,; echo "${labels[*]}")" "${two_link_args[@]}" \
            --title "two-link TOCP, case $CASE: indirect on direct solutions" \
            --out "$OUT/two_link_case_${case}_indirect_vs_direct.svg"
        png "$OUT/two_link_case_${case}_indirect_vs_direct.svg"
    fi
done
echo "figures in $OUT"
exit "$failed"
