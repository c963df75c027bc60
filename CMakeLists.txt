cmake_minimum_required(VERSION 3.22)
# C is needed: VTK (pulled by PCL) wants MPI::MPI_C (see BUILD-NOTES).
project(graspd VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRASPD_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GRASPD_BUILD_BENCHMARKS "Build the Google Benchmark programs in bench/" OFF)
option(GRASPD_SANITIZE "Sanitizers: '', 'address' (ASan+UBSan) or 'thread'" "")

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

if(GRASPD_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen turns its "glibc malloc is 16-byte aligned" shortcut off under __SANITIZE_ADDRESS__ and
  # then frees through handmade_aligned_free, while Debian's (non-ASan) PCL allocates Eigen
  # buffers with plain malloc: a VectorXf filled by PCL and freed by us is a heap-buffer-overflow.
  # Keep our Eigen allocation ABI the same as the libraries'.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
elseif(GRASPD_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# ---- dependencies (all Debian 12 packages; scripts/install-deps.sh) ----
find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(fcl REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(MPI COMPONENTS C)   # before PCL: VTK's config needs MPI::MPI_C
find_package(PCL 1.12 REQUIRED COMPONENTS common io kdtree search features filters sample_consensus segmentation)
find_package(Qhull CONFIG REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
find_package(CLI11 QUIET)
find_package(nlohmann_json 3 REQUIRED)

# Includes are written from the repository root: "grasp/types.h".
set(GRASPD_ROOT ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(proto)
add_subdirectory(grasp)
add_subdirectory(models)
add_subdirectory(sim)
add_subdirectory(server)
add_subdirectory(client)
if(GRASPD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(GRASPD_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
