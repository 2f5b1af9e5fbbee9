gallop_add_test(content_hash_test SOURCES content_hash_test.cc LIBS gallop_storage)
gallop_add_test(blob_codec_test SOURCES blob_codec_test.cc LIBS gallop_storage)
gallop_add_test(sqlite_status_test SOURCES sqlite_status_test.cc LIBS gallop_storage SQLite::SQLite3)
gallop_add_test(sqlite_store_test SOURCES sqlite_store_test.cc
  LIBS gallop_storage gallop_postgres_server SQLite::SQLite3)
gallop_add_test(sqlite_store_disk_test SOURCES sqlite_store_disk_test.cc LIBS gallop_storage SQLite::SQLite3)
gallop_add_test(postgres_store_test SOURCES postgres_store_test.cc
  LIBS gallop_storage gallop_postgres_server PostgreSQL::PostgreSQL)
