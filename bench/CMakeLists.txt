# Google Benchmark executables (names contain "bench") and the studies of docs/PERFORMANCE.md.
