# models: learning core (no transport, no grasp/ dependency) — pure numerics on Eigen matrices.
# LMNN + k-NN filter, KDE ranker (paper 002), GP classifier + PCA + t-test (paper 003),
# evaluation helpers, task predictor, trainer and CSV reader. Sources are every .cc under models/.
file(GLOB_RECURSE MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(models STATIC ${MODELS_SOURCES})
target_include_directories(models PUBLIC ${GRASPD_ROOT})
# LBFGS++ (Debian liblbfgspp-dev) is header-only in /usr/include: nothing to link.
target_link_libraries(models
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::time
  PRIVATE Threads::Threads)
