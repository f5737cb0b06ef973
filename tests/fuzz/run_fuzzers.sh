#!/bin/sh
# make fuzz: runs each libFuzzer harness for SECONDS on a copy of its seed corpus (the tree is
# never written), then prints executions, speed and coverage per harness. A crash, leak or
# broken invariant fails the run and names the saved input.
# usage: run_fuzzers.sh BUILD_DIR SECONDS HARNESS...
# FUZZ_SEED (default 1): libFuzzer's -seed; a fixed seed makes a run's inputs the same every
# time (only how far it gets in SECONDS varies), so `make test` does not fail at random on a
# new find; FUZZ_SEED=0 lets libFuzzer pick one (long exploratory runs).
set -eu
build=$1
seconds=$2
shift 2
src=$(cd "$(dirname "$0")" && pwd)
work="$build/fuzz-run"
rm -rf "$work"
mkdir -p "$work/artifacts" "$work/logs"

status=0
table=""
for h in "$@"; do
  corpus_name=${h#fuzz_}
  cp -r "$src/corpus/$corpus_name" "$work/corpus-$corpus_name"
  log="$work/logs/$h.log"
  echo "fuzz: $h for ${seconds}s"
  if ! "$build/tests/fuzz/$h" -seed="${FUZZ_SEED:-1}" -max_total_time="$seconds" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$work/artifacts/$h-" "$work/corpus-$corpus_name" >"$log" 2>&1; then
    status=1
    echo "fuzz: $h FAILED; input saved as: $(ls "$work/artifacts" | grep "^$h-" | sed "s|^|$work/artifacts/|" | tr '\n' ' ')" >&2
    tail -n 40 "$log" >&2
  fi
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -n 1 | cut -d' ' -f2)
  table="$table$(printf '%-24s %12s %10s %8s' "$h" "${execs:--}" "${speed:--}" "${cov:--}")
"
done
printf '%-24s %12s %10s %8s\n' harness execs exec/s cov
printf '%s' "$table"
exit $status
