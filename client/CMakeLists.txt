# client: graspctl. Library graspd_client_lib (cloud file → proto, printing, commands) used by
# main.cc and the tests; executable graspctl in build/bin.
add_library(graspd_client_lib STATIC cloud_convert.cc command_util.cc commands.cc gen_data_command.cc eval_command.cc eval_concordance.cc eval_data.cc eval_diff.cc eval_served.cc eval_report.cc printing.cc report_plots.cc sim_command.cc train_demos.cc
                                     train_command.cc)
target_include_directories(graspd_client_lib PUBLIC ${GRASPD_ROOT})
target_link_libraries(graspd_client_lib PUBLIC graspd_proto grasp sim gRPC::grpc++ absl::status absl::statusor
                                        PRIVATE graspd_server models opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json
                                                absl::strings absl::str_format)

add_executable(graspctl main.cc)
target_link_libraries(graspctl PRIVATE graspd_client_lib CLI11::CLI11)
