# Tests of the gallop command line (client/).
gallop_add_test(heatmap_png_test SOURCES heatmap_png_test.cc LIBS gallop_client)
gallop_add_test(bitmap_font_test SOURCES bitmap_font_test.cc LIBS gallop_client)
gallop_add_test(segmentation_ply_test SOURCES segmentation_ply_test.cc LIBS gallop_client)
gallop_add_test(analysis_report_test SOURCES analysis_report_test.cc LIBS gallop_client)
gallop_add_test(command_status_test SOURCES command_status_test.cc LIBS gallop_client)

if(GALLOP_BUILD_INTEGRATION_TESTS)
  # Starts the real binary: integration.
  gallop_add_test(gallop_cli_test SOURCES gallop_cli_test.cc LIBS gallop_client LABEL integration)
  target_compile_definitions(gallop_cli_test PRIVATE GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>"
    GALLOPD_PATH="$<TARGET_FILE:gallopd>" GALLOP_PROJECT_VERSION="${PROJECT_VERSION}")
  add_dependencies(gallop_cli_test gallop gallopd)

  # Starts the real gallopd and drives it with the real gallop binary: integration.
  gallop_add_test(remote_cli_test SOURCES remote_cli_test.cc
    LIBS gallop_gallopd_harness gallop_method gallop_io nlohmann_json::nlohmann_json absl::strings LABEL integration)
  target_compile_definitions(remote_cli_test PRIVATE GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>"
    GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(remote_cli_test gallop gallopd)

  gallop_add_test(remote_auth_cli_test SOURCES remote_auth_cli_test.cc
    LIBS gallop_gallopd_harness LABEL integration)
  target_compile_definitions(remote_auth_cli_test PRIVATE GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>"
    GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(remote_auth_cli_test gallop gallopd)
endif()

# compare / train / rank in process on tubes and small synthetic quadrupeds.
gallop_add_test(similarity_cli_test SOURCES similarity_cli_test.cc LIBS gallop_client)
