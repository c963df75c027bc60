# bench: Google Benchmark programs (built with -DGRASPD_BUILD_BENCHMARKS=ON or the `bench` preset).

# ---- sim_bench (owner: sim/) — shake-test trials per second ----
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_bench.cc AND TARGET sim)
  add_executable(sim_bench sim_bench.cc)
  target_link_libraries(sim_bench PRIVATE sim benchmark::benchmark)
  target_include_directories(sim_bench PRIVATE ${GRASPD_ROOT})
endif()
# ---- end sim_bench ----
