# client/remote/: the `gallop` subcommands that talk to gallopd over gRPC. A library of its own
# so gallop_client (the offline commands) stays free of gRPC and protobuf.

add_library(gallop_remote
  animation_commands.cc
  connection.cc
  health_command.cc
  ingest_command.cc
  progress.cc
  proto_json.cc
  query_command.cc
  query_viewer.cc
  remote_commands.cc
  remote_compare.cc
  remote_train.cc
  table.cc
  upload.cc
)
target_include_directories(gallop_remote PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gallop_remote
  PUBLIC gallop_client gallop_proto gallop_proto_options gallop_health_proto gRPC::grpc++ CLI11::CLI11 nlohmann_json::nlohmann_json
         absl::status absl::statusor absl::strings absl::str_format absl::time
  PRIVATE gallop_io)
