# server: graspd. Library graspd_server (service, conversion, validation, pool, lifecycle) used
# by main.cc and by the in-process tests; executable graspd in build/bin.
set(GRASPD_SERVER_SOURCES
  convert.cc
  grasp_planner_service.cc
  grasp_server.cc
  logging.cc
  model_repository.cc
  planner_calls.cc
  server_config.cc
  server_options.cc
  shutdown_signal.cc
  task_model_file.cc
  validate.cc
  worker_pool.cc)
add_library(graspd_server STATIC ${GRASPD_SERVER_SOURCES})
target_include_directories(graspd_server PUBLIC ${GRASPD_ROOT})
target_link_libraries(graspd_server
  PUBLIC graspd_proto grasp models gRPC::grpc++ absl::status absl::statusor absl::time spdlog::spdlog
  PRIVATE gRPC::grpc++_reflection nlohmann_json::nlohmann_json Threads::Threads)

add_executable(graspd main.cc)
target_link_libraries(graspd PRIVATE graspd_server CLI11::CLI11)
