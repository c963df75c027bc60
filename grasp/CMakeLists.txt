# grasp: the perception core (no transport). One library; sources are every .cc under grasp/.
file(GLOB_RECURSE GRASP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(grasp STATIC ${GRASP_SOURCES})
target_include_directories(grasp PUBLIC ${GRASPD_ROOT})
target_link_libraries(grasp
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings
  PRIVATE ${PCL_LIBRARIES} fcl Qhull::qhull_r opencv_core opencv_imgproc Threads::Threads)
# PCL headers are only included by a few .cc files; keep them private.
target_include_directories(grasp SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(grasp PRIVATE ${PCL_DEFINITIONS})
