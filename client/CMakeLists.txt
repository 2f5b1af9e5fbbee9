# client/: the `gallop` command line.

# The match viewer page's files, embedded (gallop_viewer_assets).
add_subdirectory(viewer)

# Everything but main(), so the tests can link the commands, the report and the picture writers.
add_library(gallop_client
  analysis_flags.cc
  analysis_report.cc
  analyze_command.cc
  bitmap_font.cc
  command_status.cc
  compare_command.cc
  completion_command.cc
  heatmap_png.cc
  input_flags.cc
  match_viewer.cc
  method_flags.cc
  rank_command.cc
  segmentation_ply.cc
  similarity_report.cc
  synth_command.cc
  train_command.cc
)
target_link_libraries(gallop_client
  PUBLIC gallop_pipeline gallop_method gallop_io gallop_synthetic CLI11::CLI11 nlohmann_json::nlohmann_json
         absl::status absl::statusor absl::strings absl::str_format absl::cord
  PRIVATE PNG::PNG gallop_viewer_assets)
target_compile_definitions(gallop_client PRIVATE GALLOP_VERSION="${PROJECT_VERSION}")

# The remote commands (gRPC client of gallopd).
add_subdirectory(remote)

add_executable(gallop main.cc)
target_compile_definitions(gallop PRIVATE GALLOP_VERSION="${PROJECT_VERSION}")
target_link_libraries(gallop PRIVATE gallop_client gallop_remote gallop_types)
