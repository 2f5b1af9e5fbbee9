# storage/: persistence behind the Store interface (store.h), implemented on SQLite and on
# PostgreSQL (libpq). Depends on
# core/ value types and the analysis results it stores (store.h: segmentations, evolving graph,
# so it links gallop_analysis); no protobuf or gRPC. sqlite3.h and libpq-fe.h stay inside the .cc
# files.
add_library(gallop_storage
  blob_codec.cc
  content_hash.cc
  database_file.cc
  migrations.cc
  open_store.cc
  pg_connection.cc
  pg_listener.cc
  pg_status.cc
  postgres_store.cc
  sqlite_connection.cc
  sqlite_status.cc
  sqlite_store.cc
  store_records.cc
)
target_include_directories(gallop_storage PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gallop_storage
  PUBLIC gallop_types gallop_analysis absl::status absl::statusor absl::synchronization absl::time absl::span
  PRIVATE SQLite::SQLite3 PostgreSQL::PostgreSQL OpenSSL::Crypto absl::flat_hash_map absl::flat_hash_set absl::strings
          nlohmann_json::nlohmann_json)
