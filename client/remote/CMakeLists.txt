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
  remote_commands.cc
  remote_compare.cc
  remote_train.cc
  table.cc
  upload.cc
  health_check.proto
)
# protoc's import root is this folder (protobuf_generate puts it first), so the generated files
# are named health_check.pb.*; writing them under gen/client/remote/ lets code include them as
# "client/remote/health_check.pb.h" like every other header of the tree.
set(gallop_remote_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${gallop_remote_gen}/client/remote)
gallop_protobuf_generate(gallop_remote PROTOC_OUT_DIR ${gallop_remote_gen}/client/remote)
target_include_directories(gallop_remote PUBLIC ${PROJECT_SOURCE_DIR} ${gallop_remote_gen})
target_link_libraries(gallop_remote
  PUBLIC gallop_client gallop_proto gRPC::grpc++ CLI11::CLI11 nlohmann_json::nlohmann_json
         absl::status absl::statusor absl::strings absl::str_format absl::time
  PRIVATE gallop_io)
