# proto: the public API (grasp.v1), the model-file schema, and the standard grpc.health.v1
# protocol (client stubs; the server uses gRPC's built-in health service). Generated C++ in one
# library, graspd_proto; includes are "grasp/v1/<name>.pb.h" / "grpc/health/v1/health.grpc.pb.h".
file(GLOB PROTO_FILES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/grasp/v1/*.proto
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/*.proto)
if(NOT PROTO_FILES)
  return()
endif()
set(PROTO_GEN_DIR ${CMAKE_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${PROTO_GEN_DIR})
set(PROTO_SRCS)
foreach(proto ${PROTO_FILES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${proto})
  get_filename_component(rel_dir ${rel} DIRECTORY)
  get_filename_component(name ${proto} NAME_WE)
  set(out ${PROTO_GEN_DIR}/${rel_dir}/${name})
  # Every .proto of the folder is a dependency: protoc reads the imported files too.
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${PROTO_GEN_DIR}
      --grpc_out=${PROTO_GEN_DIR}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${proto}
    DEPENDS ${PROTO_FILES}
    COMMENT "protoc ${rel}")
  list(APPEND PROTO_SRCS ${out}.pb.cc ${out}.grpc.pb.cc)
endforeach()
add_library(graspd_proto STATIC ${PROTO_SRCS})
target_include_directories(graspd_proto PUBLIC ${PROTO_GEN_DIR})
target_link_libraries(graspd_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
