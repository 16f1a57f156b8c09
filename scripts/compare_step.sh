#!/usr/bin/env bash
# Step time of two perf_step builds as ratios, robust to a machine whose speed drifts: the two
# binaries run alternately (old, new, old, new, ...) with the same arguments, and each adjacent
# pair of runs gives one ratio NEW / OLD of ns per particle-step (perf_step's JSON line,
# "ns_per_particle_step"). Prints every ratio, then their median and quartiles.
#
#   scripts/compare_step.sh OLD_PERF_STEP NEW_PERF_STEP [ROUNDS] -- [perf_step args]
#   scripts/compare_step.sh OLD NEW 8 -- --particles 100000 --steps 10 --threads 2
#
# ROUNDS (default 8) runs of each binary; 2 ROUNDS - 1 ratios (new/old and the next
# old/new pair both count, each as new over its neighbouring old).
set -euo pipefail
old=${1:?old perf_step binary}
new=${2:?new perf_step binary}
shift 2
rounds=8
if [[ $# -gt 0 && $1 != -- ]]; then
  rounds=$1
  shift
fi
[[ $# -gt 0 && $1 == -- ]] && shift
if ! [[ $rounds =~ ^[0-9]+$ ]] || ((rounds < 2)); then
  echo "compare_step.sh: ROUNDS: expected an integer >= 2, got '$rounds'" >&2
  exit 1
fi
ns_of() {
  local line
  line=$("$@") || { echo "compare_step.sh: failed: $*" >&2; exit 1; }
  python3 -c 'import json, sys; print(json.loads(sys.argv[1].strip().splitlines()[-1])["ns_per_particle_step"])' "$line"
}
series=()
for ((k = 0; k < rounds; k++)); do
  series+=("old $(ns_of "$old" "$@")")
  series+=("new $(ns_of "$new" "$@")")
done
printf '%s\n' "${series[@]}" | python3 -c '
import statistics, sys
runs = [(w, float(v)) for w, v in (l.split() for l in sys.stdin)]
ratios = []
for (wa, a), (wb, b) in zip(runs, runs[1:]):
    ratios.append(b / a if wa == "old" else a / b)
print("ns/particle-step old:", " ".join(f"{v:.1f}" for w, v in runs if w == "old"))
print("ns/particle-step new:", " ".join(f"{v:.1f}" for w, v in runs if w == "new"))
print("ratios new/old:", " ".join(f"{r:.3f}" for r in ratios))
q = statistics.quantiles(ratios, n=4)
print(f"new/old: median {statistics.median(ratios):.3f}, quartiles {q[0]:.3f} - {q[2]:.3f} ({len(ratios)} adjacent pairs)")
'
