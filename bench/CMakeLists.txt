# bench: Google Benchmark programs (built with -DGRASPD_BUILD_BENCHMARKS=ON or the `bench` preset).
