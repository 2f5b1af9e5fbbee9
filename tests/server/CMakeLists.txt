# Server tests. Unit tests link the server library and run in-process (label unit, also under
# the sanitizers); gallopd_test starts the real gallopd binary (label integration).

gallop_add_test(grpc_status_test SOURCES grpc_status_test.cc LIBS gallop_server)
gallop_add_test(text_rules_test SOURCES text_rules_test.cc LIBS gallop_server)
gallop_add_test(idle_watchdog_test SOURCES idle_watchdog_test.cc LIBS gallop_server)
gallop_add_test(label_index_test SOURCES label_index_test.cc LIBS gallop_server)
gallop_add_test(ingest_stream_test SOURCES ingest_stream_test.cc LIBS gallop_server gallop_io)
gallop_add_test(cpu_budget_test SOURCES cpu_budget_test.cc LIBS gallop_server)
gallop_add_test(allocator_reuse_test SOURCES allocator_reuse_test.cc LIBS gallop_server)
gallop_add_test(metrics_test SOURCES metrics_test.cc LIBS gallop_server)
gallop_add_test(logging_test SOURCES logging_test.cc LIBS gallop_server nlohmann_json::nlohmann_json)
gallop_add_test(proto_convert_test SOURCES proto_convert_test.cc LIBS gallop_server
  nlohmann_json::nlohmann_json)
gallop_add_test(option_round_trip_test SOURCES option_round_trip_test.cc
  LIBS gallop_server gallop_client CLI11::CLI11 nlohmann_json::nlohmann_json)
gallop_add_test(page_token_test SOURCES page_token_test.cc LIBS gallop_server)
gallop_add_test(server_options_test SOURCES server_options_test.cc
  LIBS gallop_server CLI11::CLI11)
gallop_add_test(auth_test SOURCES auth_test.cc LIBS gallop_server CLI11::CLI11)
gallop_add_test(model_manager_test SOURCES model_manager_test.cc
  LIBS gallop_server gallop_synthetic gallop_pipeline)
gallop_add_test(stored_analysis_test SOURCES stored_analysis_test.cc
  LIBS gallop_server gallop_synthetic gallop_io nlohmann_json::nlohmann_json)
gallop_add_test(motion_service_test SOURCES motion_service_test.cc
  LIBS gallop_server gallop_synthetic gallop_io)

if(GALLOP_BUILD_INTEGRATION_TESTS OR GALLOP_BUILD_BENCHMARKS)
  # The process harness shared with tests/bench/service_bench.cc, with client stubs of the
  # reflection service from grpc-proto (the installed gRPC library holds the server side only).
  add_library(gallop_gallopd_harness gallopd_harness.cc)
  gallop_external_grpc_protos(gallop_gallopd_harness ROOT ${GALLOP_GRPC_PROTO_DIR}
                              PROTOS grpc/reflection/v1alpha/reflection.proto)
  target_include_directories(gallop_gallopd_harness PUBLIC ${PROJECT_SOURCE_DIR}
    ${CMAKE_CURRENT_BINARY_DIR})
  target_link_libraries(gallop_gallopd_harness
    PUBLIC gallop_proto gallop_rpc_status_proto gallop_synthetic gallop_test_support gRPC::grpc++
    PRIVATE gallop_health_proto gallop_io gallop_remote SQLite::SQLite3 absl::strings)
endif()

if(GALLOP_BUILD_INTEGRATION_TESTS)
  gallop_add_test(gallopd_test SOURCES gallopd_test.cc
    LIBS gallop_gallopd_harness gallop_io nlohmann_json::nlohmann_json absl::strings absl::str_format
    LABEL integration)
  target_compile_definitions(gallopd_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>"
    GALLOP_TESTS_SERVER_DIR="${CMAKE_CURRENT_SOURCE_DIR}" GALLOP_PROJECT_VERSION="${PROJECT_VERSION}")
  add_dependencies(gallopd_test gallopd)

  # Rounds of SIGKILL during ingests and trainings, then integrity and completeness checks of
  # the database a restarted server opens (about two minutes).
  gallop_add_test(crash_consistency_test SOURCES crash_consistency_test.cc
    LIBS gallop_gallopd_harness gallop_storage absl::strings LABEL integration)
  target_compile_definitions(crash_consistency_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(crash_consistency_test gallopd)

  gallop_add_test(gallopd_hardening_test SOURCES gallopd_hardening_test.cc
    LIBS gallop_gallopd_harness gallop_io draco::draco absl::strings absl::time
    LABEL integration)
  target_compile_definitions(gallopd_hardening_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(gallopd_hardening_test gallopd)

  gallop_add_test(gallopd_metrics_test SOURCES gallopd_metrics_test.cc
    LIBS gallop_gallopd_harness LABEL integration)
  target_compile_definitions(gallopd_metrics_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>"
    GALLOP_PROJECT_VERSION="${PROJECT_VERSION}")
  add_dependencies(gallopd_metrics_test gallopd)

  gallop_add_test(gallopd_storage_test SOURCES gallopd_storage_test.cc
    LIBS gallop_gallopd_harness absl::strings absl::str_format LABEL integration)
  target_compile_definitions(gallopd_storage_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>"
    GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>")
  add_dependencies(gallopd_storage_test gallopd gallop)

  gallop_add_test(gallopd_postgres_test SOURCES gallopd_postgres_test.cc
    LIBS gallop_gallopd_harness gallop_postgres_server LABEL integration)
  target_compile_definitions(gallopd_postgres_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(gallopd_postgres_test gallopd)
  gallop_add_test(gallopd_replicas_test SOURCES gallopd_replicas_test.cc
    LIBS gallop_gallopd_harness gallop_postgres_server gallop_storage LABEL integration)
  target_compile_definitions(gallopd_replicas_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(gallopd_replicas_test gallopd)

  gallop_add_test(gallopd_auth_test SOURCES gallopd_auth_test.cc
    LIBS gallop_gallopd_harness LABEL integration)
  target_compile_definitions(gallopd_auth_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(gallopd_auth_test gallopd)
endif()
