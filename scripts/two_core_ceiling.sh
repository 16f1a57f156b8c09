#!/bin/bash
# What 2 cores give this machine for a step with nothing shared between the two: one
# 1-thread perf_step run alone, then two 1-thread runs at once (separate processes, so no
# synchronisation and no shared data; only the machine's cores, caches and memory are shared),
# then one 2-thread run; repeated R times, interleaved. The throughput of the pair of
# processes over the single one bounds what any 2-thread run of the same step can reach here.
#   bash scripts/two_core_ceiling.sh BIN R perf_step-args...
# Prints one line per repeat: ns/particle-step of the single run, of each concurrent run, of
# the 2-thread run, then the concurrent ceiling (2 single / (a + b) * ... as a speed-up) and
# the 2-thread speed-up.
bin=$1; reps=$2; shift 2
ns() { grep -o '"ns_per_particle_step": [0-9.]*' | awk '{print $2}'; }
for r in $(seq "$reps"); do
  s=$("$bin" "$@" --threads 1 | ns)
  "$bin" "$@" --threads 1 | ns > /tmp/ceil_a & "$bin" "$@" --threads 1 | ns > /tmp/ceil_b; wait
  a=$(cat /tmp/ceil_a); b=$(cat /tmp/ceil_b)
  t=$("$bin" "$@" --threads 2 | ns)
  # Pair throughput: 1/a + 1/b particle-steps per ns against the single run's 1/s.
  echo "$s $a $b $t" | awk '{printf "single %.0f  concurrent %.0f %.0f  2-thread %.0f  ceiling %.2f  speed-up %.2f\n", $1, $2, $3, $4, $1/$2 + $1/$3, $1/$4}'
done
