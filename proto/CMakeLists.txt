# proto/: the public gRPC API. gallop_proto holds the generated messages and the Motion stubs;
# code includes "gallop/v1/gallop.pb.h" and "gallop/v1/gallop.grpc.pb.h".
#
# The import root is this folder, so protoc sees the file as "gallop/v1/gallop.proto" (its name
# in descriptors and server reflection) and writes the outputs to gallop/v1/ under the binary
# dir. APPEND_PATH is deliberately not used: in CMake 3.25 it puts proto/gallop/v1 first on the
# import path, which renames the file to "gallop.proto" and the outputs to ./gallop.pb.h.

add_library(gallop_proto gallop/v1/gallop.proto)
target_include_directories(gallop_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(gallop_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

gallop_protobuf_generate(gallop_proto GRPC)

# The standard health service (grpc.health.v1) from Debian's grpc-proto, not a copy: the stubs of
# `gallop health` and the tests, and in gallopd the descriptors that let server reflection
# describe the health service gRPC serves. The import root is grpc-proto's folder, so the file
# keeps its name grpc/health/v1/health.proto and code includes "grpc/health/v1/health.grpc.pb.h".
find_path(GALLOP_GRPC_PROTO_DIR grpc/health/v1/health.proto PATHS /usr/share/grpc-proto
          DOC "Folder of grpc-proto's .proto files (Debian package grpc-proto)" REQUIRED)
add_library(gallop_health_proto)
gallop_external_grpc_protos(gallop_health_proto ROOT ${GALLOP_GRPC_PROTO_DIR}
                            PROTOS grpc/health/v1/health.proto)
target_link_libraries(gallop_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# google.rpc.Status and its error details (ErrorInfo, BadRequest), vendored unmodified under
# third_party/googleapis: the rich error model gallopd's failed calls carry.
add_library(gallop_rpc_status_proto)
gallop_external_grpc_protos(gallop_rpc_status_proto ROOT ${PROJECT_SOURCE_DIR}/third_party/googleapis
                            PROTOS google/rpc/status.proto google/rpc/error_details.proto)
target_link_libraries(gallop_rpc_status_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# The option table's entries that gallop.v1.AnalysisOptions has a field for, and their reads and
# writes by reflection: shared by the server's conversions and the remote client.
add_library(gallop_proto_options analysis_option_fields.cc)
target_include_directories(gallop_proto_options PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gallop_proto_options PUBLIC gallop_proto gallop_options)
