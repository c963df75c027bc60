# proto: the public API (grasp.v1) and the model-file schema. Generated C++ in one library.
file(GLOB PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grasp/v1/*.proto)
if(NOT PROTO_FILES)
  return()
endif()
set(PROTO_GEN_DIR ${CMAKE_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${PROTO_GEN_DIR})
set(PROTO_SRCS)
foreach(proto ${PROTO_FILES})
  get_filename_component(name ${proto} NAME_WE)
  set(out ${PROTO_GEN_DIR}/grasp/v1/${name})
  add_custom_command(
    OUTPUT ${out}.pb.cc ${out}.pb.h ${out}.grpc.pb.cc ${out}.grpc.pb.h
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${PROTO_GEN_DIR}
      --grpc_out=${PROTO_GEN_DIR}
      --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
      ${proto}
    DEPENDS ${proto}
    COMMENT "protoc ${name}.proto")
  list(APPEND PROTO_SRCS ${out}.pb.cc ${out}.grpc.pb.cc)
endforeach()
add_library(graspd_proto STATIC ${PROTO_SRCS})
target_include_directories(graspd_proto PUBLIC ${PROTO_GEN_DIR})
target_link_libraries(graspd_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
