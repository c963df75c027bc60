# server: graspd. Library graspd_server (service, conversion, validation, pool, lifecycle) used
# by main.cc and by the in-process tests; executable graspd in build/bin.
set(GRASPD_SERVER_SOURCES
  convert.cc
  grasp_planner_service.cc
  grasp_server.cc
  gripper_sim_service.cc
  logging.cc
  model_repository.cc
  answer_validation.cc
  planner_calls.cc
  server_config.cc
  server_main.cc
  server_options.cc
  shutdown_signal.cc
  sim_calls.cc
  task_model_file.cc
  validate.cc
  worker_pool.cc)
add_library(graspd_server STATIC ${GRASPD_SERVER_SOURCES})
target_include_directories(graspd_server PUBLIC ${GRASPD_ROOT})
target_link_libraries(graspd_server
  PUBLIC graspd_proto grasp models sim gRPC::grpc++ absl::status absl::statusor absl::str_format absl::time spdlog::spdlog
  PRIVATE gRPC::grpc++_reflection nlohmann_json::nlohmann_json CLI11::CLI11 Threads::Threads)

add_executable(graspd main.cc)
target_link_libraries(graspd PRIVATE graspd_server CLI11::CLI11)

# gripper-simd: the same server with only grasp.v1.GripperSim (+ health, reflection).
add_executable(gripper-simd gripper_simd_main.cc)
target_link_libraries(gripper-simd PRIVATE graspd_server CLI11::CLI11)
