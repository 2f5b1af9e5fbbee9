# server/: gallopd, the gRPC service over storage/ and core/. The library holds everything but
# main() so the tests can link the service pieces.
add_library(gallop_server
  allocator_reuse.cc
  auth.cc
  auth_authenticator.cc
  auth_flags.cc
  auth_service.cc
  change_follower.cc
  motion_decorator.cc
  compute_slots.cc
  cpu_budget.cc
  grpc_status.cc
  idle_watchdog.cc
  ingest_stream.cc
  label_index.cc
  logging.cc
  metrics.cc
  metrics_endpoint.cc
  model_manager.cc
  motion_service.cc
  page_token.cc
  query_ranking.cc
  proto_convert.cc
  readiness_gate.cc
  server_options.cc
  stored_analysis.cc
  text_rules.cc
)
target_include_directories(gallop_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gallop_server
  PUBLIC gallop_proto gallop_proto_options gallop_rpc_status_proto gallop_io gallop_storage gallop_method gallop_similarity gallop_pipeline gRPC::grpc++
         absl::status absl::statusor absl::synchronization absl::time absl::flat_hash_map
         prometheus-cpp::core
  PRIVATE CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX
          prometheus-cpp::pull absl::strings absl::str_format OpenSSL::Crypto)

add_executable(gallopd main.cc)
target_compile_definitions(gallopd PRIVATE GALLOP_VERSION="${PROJECT_VERSION}")
# The health proto's descriptors, linked whole although no code refers to them, are what lets
# server reflection describe grpc.health.v1.Health.
target_link_libraries(gallopd PRIVATE gallop_server gallop_types gRPC::grpc++_reflection CLI11::CLI11
                                      spdlog::spdlog "$<LINK_LIBRARY:WHOLE_ARCHIVE,gallop_health_proto>")
