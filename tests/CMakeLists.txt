# One GoogleTest binary per folder of the tree (so a change in one folder relinks one binary).
# Each binary takes every *_test.cc under its folder(s); helpers shared by tests live in tests/util/.
set(GRASPD_TEST_DATA_DIR ${GRASPD_ROOT}/tests/data)

function(graspd_test_binary name)
  cmake_parse_arguments(T "" "" "DIRS;LIBS" ${ARGN})
  set(srcs)
  foreach(d ${T_DIRS})
    file(GLOB_RECURSE s CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/*_test.cc)
    list(APPEND srcs ${s})
  endforeach()
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${GRASPD_ROOT})
  target_compile_definitions(${name} PRIVATE
    GRASPD_TEST_DATA_DIR="${GRASPD_TEST_DATA_DIR}"
    GRASPD_SOURCE_DIR="${GRASPD_ROOT}"
    GRASPD_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

file(GLOB TEST_UTIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/util/*.cc)
if(TEST_UTIL_SOURCES)
  add_library(graspd_test_util STATIC ${TEST_UTIL_SOURCES})
  target_include_directories(graspd_test_util PUBLIC ${GRASPD_ROOT})
  target_link_libraries(graspd_test_util PUBLIC grasp GTest::gtest)
  set(TEST_UTIL graspd_test_util)
endif()

graspd_test_binary(grasp_tests DIRS grasp LIBS grasp ${TEST_UTIL})
if(TARGET models)
  graspd_test_binary(models_tests DIRS models LIBS models ${TEST_UTIL})
endif()
if(TARGET sim)
  graspd_test_binary(sim_tests DIRS sim LIBS sim nlohmann_json::nlohmann_json ${TEST_UTIL})
endif()
if(TARGET graspd_server)
  graspd_test_binary(server_tests DIRS server integration LIBS graspd_server graspd_client_lib ${TEST_UTIL})
endif()

# The README's Python client against a real graspd process (needs Debian's python3-grpcio).
if(TARGET graspd AND EXISTS /usr/bin/python3)
  add_test(NAME python_client
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/python_client_test.sh $<TARGET_FILE:graspd> ${GRASPD_ROOT})
  set_tests_properties(python_client PROPERTIES TIMEOUT 120)
endif()
