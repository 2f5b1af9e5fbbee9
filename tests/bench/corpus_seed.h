// The real part of a benchmark corpus: a real gallopd analyses, stores and labels real uploads
// and trains its model on them, so that synthesised rows (synthetic_corpus.h) have real
// statistics to follow and the corpus mixes both.
#ifndef GALLOP_TESTS_BENCH_CORPUS_SEED_H_
#define GALLOP_TESTS_BENCH_CORPUS_SEED_H_

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace gallop::bench {

// Starts the gallopd at `gallopd_path` on `db` with `server_args` (e.g. "--method=graphs") and
// ingests the tests' small synthetic library (12 animations) and every OBJ + PC2 pair in
// `real_data` (when given), then waits until a model is trained and every upload is labelled,
// and stops the server. Progress on stderr. Errors name the upload or the server's failure.
absl::Status SeedWithRealAnalyses(const std::string& gallopd_path, const std::string& db,
                                  const std::vector<std::string>& server_args,
                                  const std::optional<std::filesystem::path>& real_data);

}  // namespace gallop::bench

#endif  // GALLOP_TESTS_BENCH_CORPUS_SEED_H_
