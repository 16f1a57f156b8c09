#!/usr/bin/env bash
# Compares two builds of `perf_step` on the nine check scenes: every particle's id, x, v, rho,
# p and a as exact bit patterns after a few steps (`perf_step --dump`). Identical files mean the
# two builds compute bit-identical states.
#
#   scripts/check_dumps.sh OLD_PERF_STEP NEW_PERF_STEP [WORK_DIR]
#
# Build a binary of a commit with, e.g.:
#   git worktree add /tmp/old COMMIT && (cd /tmp/old && cargo build --release --example perf_step)
#   scripts/check_dumps.sh /tmp/old/target/release/examples/perf_step target/release/examples/perf_step
# Exit status 0 when all nine match, 1 otherwise.
set -uo pipefail
old=${1:?old perf_step binary}
new=${2:?new perf_step binary}
work=${3:-$(mktemp -d)}
mkdir -p "$work"
cd "$(dirname "$0")/.."

all_terms="--set artificial_stress=paper --set viscosity=0.001 --set terms.laminar_viscosity=true --set xsph=true --set terms.density_diffusion.enabled=true"
power_law="--set fluid.rheology=power-law --set fluid.power_law.consistency=0.01 --set fluid.power_law.flow_index=0.5 --set fluid.power_law.viscosity_min=1e-4 --set fluid.power_law.viscosity_max=0.1 --set terms.laminar_viscosity=true"
pressure_only="--set terms.artificial_viscosity.enabled=false"
# name | arguments (walls: the dam breaks; periodic: the box; nozzles and a sparse grid: the jets)
scenes=(
  "dam-break|--particles 20000 --steps 10"
  "pressure-only|--particles 20000 --steps 10 $pressure_only"
  "all-terms|--particles 20000 --steps 10 $all_terms"
  "power-law|--particles 20000 --steps 10 $power_law"
  "jets|--scene impinging-jets --steps 2000 --warmup 0 --set dx=0.0003 --set symmetry=none --set outflow_radius=0.06"
  "box-h1.3|--scene benches/scenes/fluid-box-3d.toml --dx 0.011111111111111112 --steps 10"
  "box-h2.0|--scene benches/scenes/fluid-box-3d.toml --dx 0.011111111111111112 --steps 10 --set h_over_dx=2.0"
  "pysph-cube|--scene benches/scenes/pysph-cube-3d.toml --particles 20000 --steps 10"
  "dualsphysics|--scene benches/scenes/dualsphysics-dambreak-3d.toml --particles 20000 --steps 10 $all_terms"
)
fail=0
for entry in "${scenes[@]}"; do
  name=${entry%%|*}
  args=${entry#*|}
  # shellcheck disable=SC2086
  "$old" $args --threads 2 --dump "$work/$name.old" > /dev/null || { echo "$name: old build failed"; fail=1; continue; }
  # shellcheck disable=SC2086
  "$new" $args --threads 2 --dump "$work/$name.new" > /dev/null || { echo "$name: new build failed"; fail=1; continue; }
  n=$(($(wc -l < "$work/$name.new") - 1))
  if cmp -s "$work/$name.old" "$work/$name.new"; then
    echo "$name: identical ($n particles)"
  elif cmp -s <(awk '{$9 = ""; print}' "$work/$name.old") <(awk '{$9 = ""; print}' "$work/$name.new"); then
    # Column 9 is p: a change to the pressure written after a step alone leaves the trajectory.
    echo "$name: DIFFERENT in the pressure only; id, x, v, rho, a identical ($n particles; files in $work)"
    fail=1
  else
    echo "$name: DIFFERENT ($n particles; files in $work)"
    fail=1
  fi
done
exit $fail
