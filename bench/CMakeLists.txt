# bench: Google Benchmark programs (built with -DGRASPD_BUILD_BENCHMARKS=ON or the `bench` preset).

# ---- sim_bench (owner: sim/) — shake-test trials per second ----
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_bench.cc AND TARGET sim)
  add_executable(sim_bench sim_bench.cc)
  target_link_libraries(sim_bench PRIVATE sim benchmark::benchmark)
  target_include_directories(sim_bench PRIVATE ${GRASPD_ROOT})
endif()
# ---- end sim_bench ----

# ---- features_bench (owner: grasp/features, grasp/metrics) — ComputeFeatures / ComputeQualityMetrics ----
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/features_bench.cc AND TARGET grasp)
  add_executable(features_bench features_bench.cc)
  target_link_libraries(features_bench PRIVATE grasp benchmark::benchmark)
  target_include_directories(features_bench PRIVATE ${GRASPD_ROOT})
  target_compile_definitions(features_bench PRIVATE GRASPD_BENCH_DATA_DIR="${GRASPD_ROOT}/tests/data")
endif()
# ---- end features_bench ----

# ---- models_bench (owner: models/) — GP fit, LMNN fit, batched k-NN + KDE + GP prediction ----
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/models_bench.cc AND TARGET models)
  add_executable(models_bench models_bench.cc)
  target_link_libraries(models_bench PRIVATE models benchmark::benchmark)
  target_include_directories(models_bench PRIVATE ${GRASPD_ROOT})
endif()
# ---- end models_bench ----

# ---- grasp_bench (owner: lead) — PlanGrasps per stage and ScoreGrasps over gRPC ----
if(TARGET graspd_server AND TARGET graspd_client_lib)
  add_executable(grasp_bench grasp_bench.cc)
  target_link_libraries(grasp_bench PRIVATE graspd_server graspd_client_lib benchmark::benchmark)
  target_include_directories(grasp_bench PRIVATE ${GRASPD_ROOT})
  target_compile_definitions(grasp_bench PRIVATE GRASPD_BENCH_DATA_DIR="${GRASPD_ROOT}/tests/data")
endif()
# ---- end grasp_bench ----
