# sim: ODE parallel-jaw shake test (grasp-quality paper §IV.A), object models, procedural
# part-labelled objects, a virtual depth camera, the task teacher and the data generator. No protobuf/gRPC here. Sources: every .cc under sim/.
file(GLOB_RECURSE SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
if(SIM_SOURCES)
  add_library(sim STATIC ${SIM_SOURCES})
  target_include_directories(sim PUBLIC ${GRASPD_ROOT})
  target_link_libraries(sim
    PUBLIC grasp PkgConfig::ODE Eigen3::Eigen absl::status absl::statusor absl::strings
    PRIVATE Qhull::qhull_r nlohmann_json::nlohmann_json Threads::Threads)
endif()
