#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang in build/fuzz (only
# the libraries they need, with ASan and UBSan) and runs each one
# (docs/PERFORMANCE.md "Fuzzing").
#
#   scripts/fuzz.sh              60 s per target (FUZZ_SECONDS to change)
#   scripts/fuzz.sh --ci         CI: replay the seed corpora, then 10 s each
#   scripts/fuzz.sh TARGET...    only these targets
#   FUZZ_SECONDS=1800 scripts/fuzz.sh protocol_fuzzer
#                                one target for 30 minutes
#   FUZZ_CPU_SECONDS=1800 scripts/fuzz.sh image_fuzzer
#                                one target until it has used 30 CPU-minutes
#                                (however loaded the machine; FUZZ_SECONDS,
#                                ten times that by default, still bounds the
#                                wall time)
#
# Several fuzz.sh may run side by side in one tree once it is built (each
# target has its own files; runs.tsv is appended a row at a time), but not
# while one of them is building.
# New inputs that cover new code go to build/fuzz/corpus/<target> (kept
# between runs, not committed); crashes to build/fuzz/artifacts/, and the
# script exits non-zero. Turn a crash into a regression test next to the
# code it belongs to, and add the input to tests/fuzz/corpus/<target>/.
#
# Every run of a target is recorded as one row of build/fuzz/runs.tsv: when
# (UTC), the commit (with "+" when the tree had changes), the target, the
# mode (seeds or fuzz), the seconds asked for and taken, the inputs
# executed, the fuzzer's CPU seconds (user + system, from /usr/bin/time), the
# peak memory, the corpus size and the result (ok or failed) - what
# docs/PERFORMANCE.md reports for a long run.
set -euo pipefail
cd "$(dirname "$0")/.."

cpu_limit=${FUZZ_CPU_SECONDS:-}
if [ -n "$cpu_limit" ]; then
  seconds=${FUZZ_SECONDS:-$((10 * cpu_limit))}
else
  seconds=${FUZZ_SECONDS:-60}
fi
ci=0
targets=()
for arg in "$@"; do
  case "$arg" in
    --ci) ci=1; seconds=${FUZZ_SECONDS:-10} ;;
    -*) echo "fuzz.sh: unknown option $arg" >&2; exit 2 ;;
    *) targets+=("$arg") ;;
  esac
done
if [ ${#targets[@]} -eq 0 ]; then
  targets=(protocol_fuzzer trial_log_fuzzer table_fuzzer image_fuzzer obj_fuzzer)
fi

CC=clang CXX=clang++ cmake -S . -B build/fuzz -G Ninja \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DRELIEF_FUZZ=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DRELIEF_BUILD_TESTS=OFF -DRELIEF_BUILD_BENCH=OFF >/dev/null
cmake --build build/fuzz -j "$(nproc)" --target "${targets[@]}"

# Leaks in system libraries are known (tests/lsan.supp); UB is fatal.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p build/fuzz/artifacts
record=build/fuzz/runs.tsv
if [ ! -s "$record" ]; then
  printf 'utc\tcommit\ttarget\tmode\tseconds_asked\tseconds\tcpu_seconds\texecuted\tpeak_rss_mb\tcorpus_files\tresult\n' >"$record"
fi
commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
if [ -n "$(git status --porcelain 2>/dev/null)" ]; then commit="$commit+"; fi
# run COMMAND...: runs the fuzzer, its CPU seconds (user + system) to $cpu,
# one file a target so that two fuzz.sh can run side by side (n/a in the
# record where /usr/bin/time is not installed).
run() {
  if [ -x /usr/bin/time ]; then /usr/bin/time -f '%U %S' -o "$cpu" "$@"; else "$@"; fi
}
# watch_cpu PID LIMIT MARK: interrupts the fuzzer (PID is the shell that
# runs /usr/bin/time, which runs the fuzzer; the fuzzer's own children, such
# as the sanitizers' llvm-symbolizer, are not it) once it has used LIMIT CPU
# seconds, after creating the file MARK; libFuzzer then prints its final
# stats and exits with status 72, which only with MARK there counts as a run
# that ended well.
watch_cpu() {
  local pid=$1 limit=$2 mark=$3 fuzzer child used ticks
  ticks=$(getconf CLK_TCK)
  while kill -0 "$pid" 2>/dev/null; do
    sleep 2
    fuzzer=$pid
    while child=$(pgrep -P "$fuzzer" | head -1) && [ -n "$child" ]; do
      fuzzer=$child
      case "$(cat "/proc/$fuzzer/comm" 2>/dev/null)" in
        bash | time) ;;
        *) break ;;
      esac
    done
    used=$(awk -v t="$ticks" '{print int(($14 + $15) / t)}' \
      "/proc/$fuzzer/stat" 2>/dev/null || true)
    if [ -n "$used" ] && [ "$used" -ge "$limit" ]; then
      touch "$mark"
      kill -INT "$fuzzer" 2>/dev/null || true
      return 0
    fi
  done
}
# record TARGET MODE SECONDS_ASKED SECONDS LOG CORPUS RESULT
record() {
  local executed rss files cpus cpu=build/fuzz/$1.cpu
  cpus=$(awk 'NF == 2 && $1 ~ /^[0-9.]+$/ {printf "%.0f", $1 + $2}' "$cpu" 2>/dev/null)
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$5" | tail -1)
  rss=$(sed -n 's/^stat::peak_rss_mb: *//p' "$5" | tail -1)
  files=$(ls "$6" 2>/dev/null | wc -l)
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' \
    "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$commit" "$1" "$2" "$3" "$4" \
    "${cpus:-n/a}" "${executed:-n/a}" "${rss:-n/a}" "$files" "$7" >>"$record"
}
# show_artifacts TARGET: each input this run saved as a crash, as hex, so
# that a log that is all there is (CI's) carries what reproduces it:
# `xxd -r -p HEX > input` gives the file back.
show_artifacts() {
  local f
  for f in build/fuzz/artifacts/"$1"-*; do
    [ -f "$f" ] && [ "$f" -nt "build/fuzz/$1.start" ] || continue
    echo "fuzz.sh: $f ($(wc -c <"$f") bytes), as hex:" >&2
    head -c 65536 "$f" | od -An -v -tx1 | tr -d ' \n' | fold -w 120 >&2
    echo >&2
  done
}
status=0
for t in "${targets[@]}"; do
  bin=build/fuzz/tests/fuzz/$t
  seeds=tests/fuzz/corpus/$t
  work=build/fuzz/corpus/$t
  mkdir -p "$work"
  cpu=build/fuzz/$t.cpu
  # OpenImageIO keeps a per-thread error string that LSan reports as a
  # leak; only full malloc stacks reach the frames tests/lsan.supp names.
  # LeakSanitizer's own check at exit crashes in its tracer (signal 11) in
  # this target after the whole seed corpus (no single seed does it; the
  # image libraries' threads are the likely cause), so the image fuzzer
  # skips that one check; libFuzzer still looks for a leak after every input.
  asan=$ASAN_OPTIONS
  if [ "$t" = image_fuzzer ]; then
    asan=$asan:fast_unwind_on_malloc=0:leak_check_at_exit=0
  fi
  common=(-rss_limit_mb=2048 -timeout=20 -max_len=65536
          -artifact_prefix="build/fuzz/artifacts/$t-" -print_final_stats=1)
  # CI: a fixed seed, so that a run is the same sequence of inputs each time.
  if [ "$ci" = 1 ]; then common+=(-seed=1); fi
  echo "== $t: replaying $(ls "$seeds" | wc -l) seeds"
  start=$SECONDS
  rm -f "$cpu"
  if ! ASAN_OPTIONS=$asan run "$bin" "${common[@]}" -runs=0 "$seeds" 2>"build/fuzz/$t.replay.log"; then
    echo "fuzz.sh: $t failed on its seed corpus (build/fuzz/$t.replay.log)" >&2
    tail -30 "build/fuzz/$t.replay.log" >&2
    record "$t" seeds 0 $((SECONDS - start)) "build/fuzz/$t.replay.log" "$seeds" failed
    status=1
    continue
  fi
  record "$t" seeds 0 $((SECONDS - start)) "build/fuzz/$t.replay.log" "$seeds" ok
  asked=$seconds
  if [ -n "$cpu_limit" ]; then
    asked="cpu:$cpu_limit"
    echo "== $t: fuzzing for $cpu_limit CPU seconds (at most $seconds s)"
  else
    echo "== $t: fuzzing for ${seconds} s"
  fi
  start=$SECONDS
  rm -f "$cpu"
  touch "build/fuzz/$t.start"
  ASAN_OPTIONS=$asan run "$bin" "${common[@]}" -max_total_time="$seconds" \
    "$work" "$seeds" 2>"build/fuzz/$t.log" &
  pid=$!
  watcher=
  mark=build/fuzz/$t.cpu-limit
  rm -f "$mark"
  if [ -n "$cpu_limit" ]; then
    watch_cpu "$pid" "$cpu_limit" "$mark" &
    watcher=$!
  fi
  fuzzed=0
  wait "$pid" || fuzzed=$?
  if [ -n "$watcher" ]; then kill "$watcher" 2>/dev/null || true; fi
  if [ "$fuzzed" = 72 ] && [ -f "$mark" ]; then fuzzed=0; fi
  if [ "$fuzzed" != 0 ]; then
    echo "fuzz.sh: $t found a crash (build/fuzz/$t.log, build/fuzz/artifacts/)" >&2
    tail -40 "build/fuzz/$t.log" >&2
    show_artifacts "$t"
    record "$t" fuzz "$asked" $((SECONDS - start)) "build/fuzz/$t.log" "$work" failed
    status=1
    continue
  fi
  record "$t" fuzz "$asked" $((SECONDS - start)) "build/fuzz/$t.log" "$work" ok
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "build/fuzz/$t.log" |
    tr '\n' ' '
  echo
done
echo "fuzz.sh: recorded in $record"
exit $status
