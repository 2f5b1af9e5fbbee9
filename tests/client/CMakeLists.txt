# Tests of the gallop command line (client/).
gallop_add_test(heatmap_png_test SOURCES heatmap_png_test.cc LIBS gallop_client)
gallop_add_test(bitmap_font_test SOURCES bitmap_font_test.cc LIBS gallop_client)
gallop_add_test(segmentation_ply_test SOURCES segmentation_ply_test.cc LIBS gallop_client)
gallop_add_test(analysis_report_test SOURCES analysis_report_test.cc LIBS gallop_client)
gallop_add_test(command_status_test SOURCES command_status_test.cc LIBS gallop_client)
gallop_add_test(match_viewer_test SOURCES match_viewer_test.cc LIBS gallop_client)

if(GALLOP_BUILD_INTEGRATION_TESTS)
  # Starts the real binary: integration.
  gallop_add_test(gallop_cli_test SOURCES gallop_cli_test.cc LIBS gallop_client assimp::assimp LABEL integration)
  target_compile_definitions(gallop_cli_test PRIVATE GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>"
    GALLOPD_PATH="$<TARGET_FILE:gallopd>" GALLOP_PROJECT_VERSION="${PROJECT_VERSION}")
  add_dependencies(gallop_cli_test gallop gallopd)

  # Starts the real gallopd and drives it with the real gallop binary: integration.
  gallop_add_test(remote_cli_test SOURCES remote_cli_test.cc
    LIBS gallop_gallopd_harness gallop_method gallop_io gallop_proto_options nlohmann_json::nlohmann_json
    absl::strings LABEL integration)
  target_compile_definitions(remote_cli_test PRIVATE GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>"
    GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(remote_cli_test gallop gallopd)

  gallop_add_test(remote_auth_cli_test SOURCES remote_auth_cli_test.cc
    LIBS gallop_gallopd_harness LABEL integration)
  target_compile_definitions(remote_auth_cli_test PRIVATE GALLOP_CLI_BINARY="$<TARGET_FILE:gallop>"
    GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(remote_auth_cli_test gallop gallopd)

  # The page `gallop rank --html-out` writes, opened from file:// in Debian's headless Chromium
  # (playwright-core from the viewer's npm packages): integration. Skips (77) without Chromium.
  add_test(NAME match_viewer_page_test
    COMMAND ${GALLOP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/match_viewer_page_test.mjs)
  set_tests_properties(match_viewer_page_test PROPERTIES LABELS integration SKIP_RETURN_CODE 77
    ENVIRONMENT "GALLOP_CLI_BINARY=$<TARGET_FILE:gallop>;GALLOP_VIEWER_NODE_MODULES=${GALLOP_VIEWER_NODE_MODULES}")
endif()

# compare / train / rank in process on tubes and small synthetic quadrupeds.
gallop_add_test(similarity_cli_test SOURCES similarity_cli_test.cc LIBS gallop_client)
