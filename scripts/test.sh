#!/usr/bin/env bash
# The whole test suite, as CI runs it: installs what is missing, builds the
# release tree and the AddressSanitizer/UBSan tree (warnings as errors), runs
# every test in both through CTest, then the fuzz targets briefly (their seed
# corpora and 10 s each, in a clang tree of their own: scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
jobs=$(nproc)

echo "== formatting (clang-format, .clang-format)"
git ls-files '*.cc' '*.h' | xargs clang-format --dry-run --Werror

echo "== release build"
./scripts/build.sh
echo "== release tests"
ctest --test-dir build/release --output-on-failure -j "$jobs"

echo "== sanitizer build"
# -O1 -g1 (line tables): half the compile time of -O2 -g, and still the
# file and line of every frame in a sanitizer report.
cmake -S . -B build/asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DRELIEF_WERROR=ON -DRELIEF_SANITIZE=ON -DRELIEF_BUILD_BENCH=OFF >/dev/null
cmake --build build/asan -j "$jobs"
echo "== sanitizer tests"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan.supp:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build/asan --output-on-failure -j "$jobs" -LE no-sanitizer
echo "== fuzzing"
./scripts/fuzz.sh --ci
echo "== all tests passed"
