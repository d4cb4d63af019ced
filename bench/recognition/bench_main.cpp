// Entry point of binpick_bench_recognition.
#include <benchmark/benchmark.h>

BENCHMARK_MAIN();
