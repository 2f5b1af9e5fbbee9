// Drives a real gallopd (started on a free loopback port with a temporary database, through
// tests/server/gallopd_harness.h) with the real `gallop` binary: the remote commands' output,
// their JSON, their exit codes and messages, on animations written by `gallop synth`.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "absl/strings/str_split.h"
#include "core/io/pc2.h"
#include "core/method.h"
#include "core/option_table.h"
#include "proto/analysis_option_fields.h"
#include "tests/core/io/gltf_builder.h"
#include "tests/option_values.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

using RunResult = testing::CommandResult;
using ::gallop::testing::IsOk;

// Runs `gallop args...` with GALLOP_SERVER unset (every call names its server), stdout through
// the pipe and stderr through a file in `scratch`.
RunResult RunGallop(const fs::path& scratch, const std::vector<std::string>& args) {
  return testing::RunCommand(GALLOP_CLI_BINARY, args, scratch, "env -u GALLOP_SERVER");
}

json ParseJson(const RunResult& r) {
  json j = json::parse(r.out, nullptr, /*allow_exceptions=*/false);
  EXPECT_FALSE(j.is_discarded()) << "not JSON:\n" << r.out << "\nstderr:\n" << r.err;
  return j;
}

// Two bodies x three motions, 12 frames each: small enough that the six uploads and the first
// model take a few seconds.
constexpr int kFrames = 12;
const std::vector<std::string> kBodies = {"pony", "greyhound"};
const std::vector<std::string> kMotions = {"walk", "gallop", "jump"};

class RemoteCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const RunResult synth =
        RunGallop(dir_.path(), {"synth", "--out", (dir_.path() / "syn").string(), "--frames",
                                std::to_string(kFrames), "--bodies", "pony,greyhound", "--motions",
                                "walk,gallop,jump", "--no-tubes"});
    ASSERT_EQ(synth.exit_code, 0) << synth.err;
  }

  void TearDown() override {
    if (server_ != nullptr) {
      if (HasFailure()) std::cerr << "gallopd log:\n" << server_->Log();
      EXPECT_EQ(server_->Stop(), 0);
    }
  }

  // The first model trains on its own once every animation of the library is stored, and the
  // corpus never grows enough to retrain, so every answer of a test comes from one model.
  void StartServer(std::vector<std::string> extra_args = {}) {
    testing::GallopdOptions options;
    options.db = (dir_.path() / "gallop.db").string();
    options.args = {"--min-train-animations=" + std::to_string(kBodies.size() * kMotions.size()),
                    "--retrain-factor=0", "--log-level=warn"};
    options.args.insert(options.args.end(), extra_args.begin(), extra_args.end());
    std::string error;
    server_ = testing::GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
  }

  // `gallop args... --server ADDRESS`.
  RunResult Remote(std::vector<std::string> args) {
    args.push_back("--server");
    args.push_back(server_->address());
    return RunGallop(dir_.path(), args);
  }

  std::string SynthPath(const std::string& body, const std::string& motion) const {
    return (dir_.path() / "syn" / (body + "-" + motion + "-syn.obj")).string();
  }

  // Ingests the whole library (one call, tagged by body) and returns name -> id.
  std::map<std::string, int64_t> IngestLibrary() {
    std::map<std::string, int64_t> ids;
    for (const std::string& body : kBodies) {
      std::vector<std::string> args = {"ingest", "--json", "--tag", body};
      for (const std::string& motion : kMotions) args.push_back(SynthPath(body, motion));
      const RunResult r = Remote(args);
      EXPECT_EQ(r.exit_code, 0) << r.err;
      const json j = ParseJson(r);
      for (const json& a : j["animations"]) ids[a["name"]] = a["id"].get<int64_t>();
    }
    return ids;
  }

  // Polls until the automatically trained model answers a query (FAILED_PRECONDITION before).
  void WaitForModel(int64_t any_id) {
    for (int attempt = 0; attempt < 300; ++attempt) {
      const RunResult r = Remote({"query", "--id", std::to_string(any_id), "-k", "1", "--json"});
      if (r.exit_code == 0) return;
      ASSERT_THAT(r.err, HasSubstr("FAILED_PRECONDITION"));
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    FAIL() << "no model after 60 s";
  }

  void ExpectServerEqualsOffline(const std::string& method);

  testing::TempDir dir_;
  std::unique_ptr<testing::GallopdProcess> server_;
};

TEST_F(RemoteCliTest, IngestPrintsEveryIdAndListAndShowDescribeThem) {
  StartServer();
  const std::map<std::string, int64_t> ids = IngestLibrary();
  ASSERT_EQ(ids.size(), kBodies.size() * kMotions.size());
  std::set<int64_t> distinct;
  for (const auto& [name, id] : ids) distinct.insert(id);
  EXPECT_EQ(distinct.size(), ids.size());

  const RunResult list = Remote({"list", "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  const json listed = ParseJson(list);
  EXPECT_EQ(listed["total_count"], ids.size());
  ASSERT_EQ(listed["animations"].size(), ids.size());
  for (const json& a : listed["animations"]) {
    ASSERT_TRUE(ids.count(a["name"])) << a["name"];
    EXPECT_EQ(a["id"], ids.at(a["name"]));
    EXPECT_EQ(a["summary"]["frames"], kFrames);
    const std::string body =
        a["name"].get<std::string>().substr(0, a["name"].get<std::string>().find('-'));
    EXPECT_EQ(a["tags"], json::array({body}));
  }
  const RunResult tagged = Remote({"list", "--tag", "pony"});
  ASSERT_EQ(tagged.exit_code, 0) << tagged.err;
  EXPECT_THAT(tagged.out, HasSubstr("pony-walk-syn"));
  EXPECT_THAT(tagged.out, Not(HasSubstr("greyhound-walk-syn")));

  const int64_t id = ids.at("pony-gallop-syn");
  const RunResult show = Remote({"show", std::to_string(id), "--json"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  const json shown = ParseJson(show);
  EXPECT_EQ(shown["animation"]["id"], id);
  EXPECT_EQ(shown["animation"]["name"], "pony-gallop-syn");
  const json& summary = shown["analysis"]["summary"];
  EXPECT_EQ(summary["frames"], kFrames);
  EXPECT_EQ(shown["analysis"]["key_frames"].size(), summary["key_frames"].get<size_t>());
  EXPECT_EQ(shown["analysis"]["temporal_segments"].size(),
            summary["temporal_segments"].get<size_t>());
  // Key frames partition the frames, in order.
  int next = 0;
  for (const json& k : shown["analysis"]["key_frames"]) {
    EXPECT_EQ(k["frames"]["first"], next);
    next = k["frames"]["last"].get<int>() + 1;
  }
  EXPECT_EQ(next, kFrames);

  const RunResult text = Remote({"show", std::to_string(id)});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("pony-gallop-syn"));
  EXPECT_THAT(text.out,
              HasSubstr("evolving graph: " + summary["key_frames"].dump() + " key frames"));
}

TEST_F(RemoteCliTest, QueryRanksTheSourceFirstWithRhoOneAndCompareAgrees) {
  StartServer();
  const std::map<std::string, int64_t> ids = IngestLibrary();
  const int64_t source = ids.at("greyhound-gallop-syn");
  WaitForModel(source);

  const RunResult by_id = Remote({"query", "--id", std::to_string(source), "--json"});
  ASSERT_EQ(by_id.exit_code, 0) << by_id.err;
  const json results = ParseJson(by_id)["results"];
  ASSERT_EQ(results.size(), ids.size());
  EXPECT_EQ(results[0]["id"], source);
  EXPECT_NEAR(results[0]["rho"].get<double>(), 1.0, 1e-9);
  // Matched with itself, every key frame aligns with itself.
  const RunResult show = Remote({"show", std::to_string(source), "--json"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  const json& self = results[0]["matched_frames"];
  ASSERT_EQ(self.size(), ParseJson(show)["animation"]["summary"]["key_frames"].get<size_t>());
  for (size_t k = 0; k < self.size(); ++k) {
    EXPECT_EQ(self[k]["query_key_frame"], k);
    EXPECT_EQ(self[k]["target_key_frame"], k);
    EXPECT_EQ(self[k]["query"], self[k]["target"]);
  }
  EXPECT_NEAR(results[0]["score"].get<double>(), 1.0, 1e-9);
  for (size_t i = 1; i < results.size(); ++i) {
    EXPECT_GE(results[i - 1]["score"].get<double>(), results[i]["score"].get<double>());
  }

  // The same file uploaded analyses to the same labels: the stored copy is an exact match.
  const RunResult by_file =
      Remote({"query", SynthPath("greyhound", "gallop"), "-k", "3", "--json"});
  ASSERT_EQ(by_file.exit_code, 0) << by_file.err;
  const json uploaded = ParseJson(by_file);
  ASSERT_EQ(uploaded["results"].size(), 3u);
  EXPECT_EQ(uploaded["results"][0]["id"], source);
  EXPECT_NEAR(uploaded["results"][0]["rho"].get<double>(), 1.0, 1e-9);
  EXPECT_EQ(uploaded["query"]["summary"]["frames"], kFrames);

  // Tag filter and threshold.
  const RunResult tagged =
      Remote({"query", "--id", std::to_string(source), "--tag", "pony", "--json"});
  ASSERT_EQ(tagged.exit_code, 0) << tagged.err;
  const json pony = ParseJson(tagged)["results"];
  EXPECT_EQ(pony.size(), kMotions.size());
  for (const json& r : pony) EXPECT_EQ(r["tags"], json::array({"pony"}));
  const RunResult strict =
      Remote({"query", "--id", std::to_string(source), "--min-rho", "0.999", "--json"});
  ASSERT_EQ(strict.exit_code, 0) << strict.err;
  for (const json& r : ParseJson(strict)["results"]) EXPECT_GE(r["rho"].get<double>(), 0.999);

  // The table: a header, a rule, one row per result, the source on the first row.
  const RunResult table = Remote({"query", "--id", std::to_string(source), "-k", "2"});
  ASSERT_EQ(table.exit_code, 0) << table.err;
  EXPECT_THAT(table.out, HasSubstr("rank"));
  EXPECT_THAT(table.out, HasSubstr("rho"));
  EXPECT_THAT(table.out, HasSubstr("matched frames"));
  const std::vector<std::string> lines = absl::StrSplit(table.out, '\n');
  ASSERT_GE(lines.size(), 5u) << table.out;
  EXPECT_THAT(lines[3], ::testing::ContainsRegex("^ +1 +" + std::to_string(source) +
                                                 " +greyhound-gallop-syn +1\\.000 "));

  // Compare on the server gives the rho the query ranked by.
  const json& second = results[1];
  const RunResult compare = Remote(
      {"compare", std::to_string(source), std::to_string(second["id"].get<int64_t>()), "--json"});
  ASSERT_EQ(compare.exit_code, 0) << compare.err;
  const json compared = ParseJson(compare);
  EXPECT_EQ(compared["mode"], "server");
  EXPECT_NEAR(compared["rho"].get<double>(), second["rho"].get<double>(), 1e-12);
  const json& pairs = compared["matched_frames"];
  ASSERT_EQ(pairs.size(), second["matched_frames"].size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    EXPECT_EQ(pairs[i]["a"], second["matched_frames"][i]["query"]);
    EXPECT_EQ(pairs[i]["b"], second["matched_frames"][i]["target"]);
  }
  // Two ids the server does not hold: NOT_FOUND, not an attempt to read files "998" and "999".
  const RunResult unknown = Remote({"compare", "998", "999"});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_THAT(unknown.err, HasSubstr("NOT_FOUND"));
}

// window.GALLOP_MATCHES of the viewer's matches.js in `dir`.
json ReadViewerData(const fs::path& dir) {
  std::ifstream in(dir / "matches.js");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string prefix = "window.GALLOP_MATCHES = ";
  EXPECT_EQ(text.rfind(prefix, 0), 0u) << text.substr(0, 100);
  return json::parse(text.substr(prefix.size(), text.rfind(';') - prefix.size()));
}

TEST_F(RemoteCliTest, QueryHtmlOutShowsTheStoredFramesAndSegmentsOfEveryResult) {
  StartServer();
  const std::map<std::string, int64_t> ids = IngestLibrary();
  const int64_t source = ids.at("greyhound-gallop-syn");
  WaitForModel(source);

  const fs::path view = dir_.path() / "view";
  const RunResult r = Remote(
      {"query", "--id", std::to_string(source), "-k", "3", "--json", "--html-out", view.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json results = ParseJson(r)["results"];
  for (const char* file : {"index.html", "match_viewer.js", "three.js", "matches.js"}) {
    EXPECT_TRUE(fs::is_regular_file(view / file)) << file;
  }
  const json page = ReadViewerData(view);
  ASSERT_EQ(page["matches"].size(), 3u);
  const json& query = page["query"];
  EXPECT_EQ(query["frames"], kFrames);
  ASSERT_FALSE(query["key_frames"].empty());
  for (size_t i = 0; i < 3; ++i) {
    const json& m = page["matches"][i];
    EXPECT_EQ(m["rank"], i + 1);
    EXPECT_EQ(m["rho"], results[i]["rho"]);
    EXPECT_EQ(m["score"], results[i]["score"]);
    EXPECT_EQ(m["e_value"].is_null(), !results[i].contains("e_value"));
    EXPECT_EQ(m["animation"]["frames"], kFrames);
    EXPECT_THAT(m["animation"]["name"].get<std::string>(),
                HasSubstr("(id " + std::to_string(results[i]["id"].get<int64_t>()) + ")"));
    ASSERT_FALSE(m["animation"]["key_frames"].empty());
  }
  // The best match is the query itself: every key frame pairs with itself, one block over all
  // frames, with the same frames and segment colours.
  const json& self = page["matches"][0];
  ASSERT_EQ(self["matched_frames"].size(), 1u);
  EXPECT_EQ(self["matched_frames"][0]["query"], (json{{"first", 0}, {"last", kFrames - 1}}));
  EXPECT_EQ(self["matched_frames"][0]["match"], (json{{"first", 0}, {"last", kFrames - 1}}));
  EXPECT_EQ(self["animation"]["positions"], query["positions"]);
  EXPECT_EQ(self["animation"]["key_frames"], query["key_frames"]);

  // An uploaded query is not stored: its frames are shown, without segments.
  const fs::path upload_view = dir_.path() / "upload-view";
  const RunResult uploaded = Remote(
      {"query", SynthPath("greyhound", "gallop"), "-k", "2", "--html-out", upload_view.string()});
  ASSERT_EQ(uploaded.exit_code, 0) << uploaded.err;
  const json upload_page = ReadViewerData(upload_view);
  EXPECT_EQ(upload_page["query"]["frames"], kFrames);
  EXPECT_TRUE(upload_page["query"]["key_frames"].empty());
  EXPECT_EQ(upload_page["matches"].size(), 2u);

  // Under DTW the page shows each result's distance (rho and score are Smith-Waterman's).
  const fs::path dtw_view = dir_.path() / "dtw-view";
  const RunResult dtw = Remote({"query", "--id", std::to_string(source), "-k", "2", "--aligner",
                                "dtw", "--json", "--html-out", dtw_view.string()});
  ASSERT_EQ(dtw.exit_code, 0) << dtw.err;
  const json dtw_results = ParseJson(dtw)["results"];
  const json dtw_page = ReadViewerData(dtw_view);
  ASSERT_EQ(dtw_page["matches"].size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(dtw_page["matches"][i]["distance"], dtw_results[i]["distance"]);
  }
  EXPECT_TRUE(page["matches"][0]["distance"].is_null());
}

// The service answers as the offline commands do: a model trained offline on the same files with
// the same settings is the server's model, so `gallop compare` and `gallop rank` with it give the
// server's rho (and, for a method that weighs in histograms, score and histogram affinity),
// matched frames and ranking.
void RemoteCliTest::ExpectServerEqualsOffline(const std::string& method) {
  StartServer({"--method=" + method});
  const std::map<std::string, int64_t> ids = IngestLibrary();
  WaitForModel(ids.begin()->second);
  std::vector<std::string> paths;
  std::map<std::string, std::string> name_of_path;
  for (const std::string& body : kBodies) {
    for (const std::string& motion : kMotions) {
      paths.push_back(SynthPath(body, motion));
      name_of_path[paths.back()] = body + "-" + motion + "-syn";
    }
  }
  const std::string model = (dir_.path() / "offline.bin").string();
  std::vector<std::string> train = {"train", "--out", model, "-q", "--method", method};
  train.insert(train.end(), paths.begin(), paths.end());
  const RunResult trained = RunGallop(dir_.path(), train);
  ASSERT_EQ(trained.exit_code, 0) << trained.err;
  const bool fused = MethodByName(method)->histogram_weight > 0;

  const std::string a = "pony-gallop-syn", b = "greyhound-gallop-syn";
  const RunResult remote =
      Remote({"compare", std::to_string(ids.at(a)), std::to_string(ids.at(b)), "--json"});
  ASSERT_EQ(remote.exit_code, 0) << remote.err;
  const RunResult offline = RunGallop(
      dir_.path(), {"compare", SynthPath("pony", "gallop"), SynthPath("greyhound", "gallop"),
                    "--model", model, "--json", "-q", "--method", method});
  ASSERT_EQ(offline.exit_code, 0) << offline.err;
  const json r = ParseJson(remote), o = ParseJson(offline);
  EXPECT_NEAR(r["rho"].get<double>(), o["rho"].get<double>(), 1e-12);
  EXPECT_NEAR(r["score"].get<double>(), o["score"].get<double>(), 1e-12);
  EXPECT_EQ(r.contains("histogram_affinity"), fused);
  EXPECT_EQ(o.contains("histogram_affinity"), fused);
  if (fused) {
    EXPECT_NEAR(r["histogram_affinity"].get<double>(), o["histogram_affinity"].get<double>(),
                1e-12);
  }
  ASSERT_EQ(r["matched_frames"].size(), o["matched_frames"].size());
  for (size_t i = 0; i < r["matched_frames"].size(); ++i) {
    EXPECT_EQ(r["matched_frames"][i]["a"], o["matched_frames"][i]["a"]) << i;
    EXPECT_EQ(r["matched_frames"][i]["b"], o["matched_frames"][i]["b"]) << i;
  }

  const RunResult query = Remote({"query", "--id", std::to_string(ids.at(a)), "--json"});
  ASSERT_EQ(query.exit_code, 0) << query.err;
  std::vector<std::string> rank_args = {"rank", SynthPath("pony", "gallop")};
  rank_args.insert(rank_args.end(), paths.begin(), paths.end());
  rank_args.insert(rank_args.end(), {"--model", model, "--json", "-q", "--method", method});
  const RunResult ranked = RunGallop(dir_.path(), rank_args);
  ASSERT_EQ(ranked.exit_code, 0) << ranked.err;
  const json served = ParseJson(query)["results"], local = ParseJson(ranked)["results"];
  ASSERT_EQ(served.size(), paths.size());
  ASSERT_EQ(local.size(), paths.size());
  for (size_t k = 0; k < paths.size(); ++k) {
    EXPECT_EQ(served[k]["name"], name_of_path.at(local[k]["path"].get<std::string>())) << k;
    EXPECT_NEAR(served[k]["rho"].get<double>(), local[k]["rho"].get<double>(), 1e-12) << k;
    EXPECT_NEAR(served[k]["score"].get<double>(), local[k]["score"].get<double>(), 1e-12) << k;
    EXPECT_EQ(served[k].contains("histogram_affinity"), fused) << k;
    if (fused) {
      EXPECT_NEAR(served[k]["histogram_affinity"].get<double>(),
                  local[k]["histogram_affinity"].get<double>(), 1e-12)
          << k;
    }
  }
}

TEST_F(RemoteCliTest, ServerCompareAndQueryEqualTheOfflineCommandsUnderTheSameModel) {
  ExpectServerEqualsOffline("graphs");
}

TEST_F(RemoteCliTest, WithoutAMethodServerAndOfflineCommandsRunTheFusedOne) {
  // "default" on both sides is what a server and a `gallop` started without --method run.
  ExpectServerEqualsOffline("default");
}

TEST_F(RemoteCliTest, UnderTheFusedMethodServerScoresAndHistogramAffinitiesEqualTheOfflineOnes) {
  ExpectServerEqualsOffline("fused");
}

TEST_F(RemoteCliTest, UnderTheMotionMethodServerFrameCodeAffinitiesEqualTheOfflineOnes) {
  // The server trains the frame codebook on the stored histograms, the offline train on the
  // files' own: the same rows in the same order give the same codes and scores.
  ExpectServerEqualsOffline("motion");
}

TEST_F(RemoteCliTest, RemoteTrainMakesANewModelVersionOnTheWholeCorpus) {
  StartServer();
  const std::map<std::string, int64_t> ids = IngestLibrary();
  WaitForModel(ids.begin()->second);
  const RunResult before = Remote({"query", "--id", std::to_string(ids.begin()->second), "--json"});
  ASSERT_EQ(before.exit_code, 0) << before.err;
  const int64_t old_version = ParseJson(before)["model_version"];

  const RunResult train = Remote({"train", "--json"});
  ASSERT_EQ(train.exit_code, 0) << train.err;
  const json model = ParseJson(train);
  EXPECT_GT(model["version"].get<int64_t>(), old_version);
  EXPECT_EQ(model["trained_on_animations"], ids.size());

  const RunResult after = Remote({"query", "--id", std::to_string(ids.begin()->second), "--json"});
  ASSERT_EQ(after.exit_code, 0) << after.err;
  EXPECT_EQ(ParseJson(after)["model_version"], model["version"]);
}

TEST_F(RemoteCliTest, ExportedFramesReingestToTheSameId) {
  StartServer();
  const RunResult ingest = Remote({"ingest", "--json", SynthPath("pony", "walk")});
  ASSERT_EQ(ingest.exit_code, 0) << ingest.err;
  const json first = ParseJson(ingest)["animations"][0];
  const int64_t id = first["id"];
  EXPECT_FALSE(first["already_existed"].get<bool>());

  const fs::path exported = dir_.path() / "exported";
  const RunResult out = Remote({"export", std::to_string(id), exported.string()});
  ASSERT_EQ(out.exit_code, 0) << out.err;
  for (int p = 0; p < kFrames; ++p) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.drc", p);
    EXPECT_TRUE(fs::is_regular_file(exported / name)) << name;
  }
  EXPECT_FALSE(fs::exists(exported / "frame_0012.drc"));

  const RunResult again = Remote({"ingest", "--json", exported.string()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const json second = ParseJson(again)["animations"][0];
  EXPECT_EQ(second["id"], id);
  EXPECT_TRUE(second["already_existed"].get<bool>());
  EXPECT_EQ(second["content_hash"], first["content_hash"]);

  // Exporting into a folder that already holds frames would mix two animations.
  const RunResult twice = Remote({"export", std::to_string(id), exported.string()});
  EXPECT_EQ(twice.exit_code, 1);
  EXPECT_THAT(twice.err, HasSubstr("already holds frame_"));
}

TEST_F(RemoteCliTest, DeletedAnimationIsNotFoundAfterwards) {
  StartServer();
  const RunResult ingest =
      Remote({"ingest", "--json", SynthPath("pony", "walk"), SynthPath("pony", "jump")});
  ASSERT_EQ(ingest.exit_code, 0) << ingest.err;
  const json stored = ParseJson(ingest)["animations"];
  ASSERT_EQ(stored.size(), 2u);
  const std::string id = std::to_string(stored[0]["id"].get<int64_t>());

  const RunResult removed = Remote({"delete", id});
  ASSERT_EQ(removed.exit_code, 0) << removed.err;
  EXPECT_THAT(removed.out, HasSubstr("deleted animation " + id));

  const RunResult show = Remote({"show", id});
  EXPECT_EQ(show.exit_code, 1);
  EXPECT_THAT(show.err, HasSubstr("NOT_FOUND"));
  EXPECT_THAT(show.err, HasSubstr("show " + id));
  const RunResult again = Remote({"delete", id});
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_THAT(again.err, HasSubstr("NOT_FOUND"));

  const RunResult list = Remote({"list", "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(ParseJson(list)["total_count"], 1);
}

TEST_F(RemoteCliTest, UpdateRenamesAndRetagsAndListFullShowsWhatShowShows) {
  StartServer();
  const RunResult ingest = Remote({"ingest", "--json", "--tag", "pony", SynthPath("pony", "walk")});
  ASSERT_EQ(ingest.exit_code, 0) << ingest.err;
  const std::string id = std::to_string(ParseJson(ingest)["animations"][0]["id"].get<int64_t>());

  const RunResult renamed =
      Remote({"update", id, "--name", "pony at a walk", "--tag", "gait", "--tag", "pony"});
  ASSERT_EQ(renamed.exit_code, 0) << renamed.err;
  EXPECT_THAT(renamed.out, HasSubstr("animation " + id + ": pony at a walk"));
  EXPECT_THAT(renamed.out, HasSubstr("gait,pony"));

  const RunResult gait = Remote({"list", "--json", "--tag", "gait", "--view", "full"});
  ASSERT_EQ(gait.exit_code, 0) << gait.err;
  const json listed = ParseJson(gait)["animations"];
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0]["name"], "pony at a walk");
  const RunResult show = Remote({"show", id, "--json"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  EXPECT_EQ(listed[0], ParseJson(show)["animation"]);
  EXPECT_GT(listed[0]["summary"]["deformed_voxels"].get<int64_t>(), 0);
  const RunResult basic = Remote({"list", "--json", "--view", "basic"});
  ASSERT_EQ(basic.exit_code, 0) << basic.err;
  EXPECT_EQ(ParseJson(basic)["animations"][0]["summary"]["deformed_voxels"], 0);

  // Only the name changes; the tags stay.
  const RunResult name_only = Remote({"update", id, "--name", "walk", "--json"});
  ASSERT_EQ(name_only.exit_code, 0) << name_only.err;
  EXPECT_EQ(ParseJson(name_only)["tags"], json({"gait", "pony"}));
  const RunResult cleared = Remote({"update", id, "--clear-tags", "--json"});
  ASSERT_EQ(cleared.exit_code, 0) << cleared.err;
  EXPECT_EQ(ParseJson(cleared)["tags"], json::array());
  EXPECT_EQ(ParseJson(cleared)["name"], "walk");

  const RunResult missing = Remote({"update", "999", "--name", "x"});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("NOT_FOUND"));
  EXPECT_THAT(missing.err, HasSubstr("update 999"));
  const RunResult blank = Remote({"update", id, "--name", " "});
  EXPECT_EQ(blank.exit_code, 1);
  EXPECT_THAT(blank.err, HasSubstr("animation.name"));
  const RunResult nothing = Remote({"update", id});
  EXPECT_NE(nothing.exit_code, 0);
  EXPECT_THAT(nothing.err, HasSubstr("nothing to change"));
}

TEST_F(RemoteCliTest, GltfClipIngestsAsTheSameAnimationAsItsObjPc2) {
  StartServer();
  absl::StatusOr<DeformingMesh> walk = ReadObjPc2(SynthPath("pony", "walk"));
  ASSERT_THAT(walk, IsOk());
  const DeformingMesh rounded = testing::RoundedTo4096ths(*walk);
  const fs::path pc2 = dir_.path() / "walk.obj";
  ASSERT_THAT(WriteObjPc2(rounded, pc2), IsOk());
  testing::GltfBuilder gltf = testing::MorphTargetFile(rounded, 30, "walk");
  gltf.AddChannel(1, "idle", 0, "translation", {0, 1}, {0, 0, 0, 0, 0, 0});
  const fs::path file = dir_.path() / "pony.glb";
  ASSERT_TRUE(gltf.Write(file, true));

  const RunResult first = Remote({"ingest", "--json", pc2.string()});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const RunResult unchosen = Remote({"ingest", "--json", file.string()});
  EXPECT_EQ(unchosen.exit_code, 1);
  EXPECT_THAT(unchosen.err, HasSubstr("holds 2 animations"));
  const RunResult again = Remote({"ingest", "--json", "--animation", "walk", file.string()});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const json stored = ParseJson(again)["animations"][0];
  EXPECT_EQ(stored["id"], ParseJson(first)["animations"][0]["id"]);
  EXPECT_TRUE(stored["already_existed"].get<bool>());
}

TEST_F(RemoteCliTest, BadInputFilesFailNamingThemAndTheServerKeepsServing) {
  StartServer();
  const fs::path bad_obj = dir_.path() / "broken.obj";
  std::ofstream(bad_obj) << "v 0 0 0\nf 1 2 3 oops\n";
  std::ofstream(dir_.path() / "broken.pc2") << "not a point cache";
  const fs::path bad_drc = dir_.path() / "noise";
  fs::create_directories(bad_drc);
  std::ofstream(bad_drc / "frame_0000.drc") << "DRACO but not really";
  std::ofstream(bad_drc / "frame_0001.drc") << "neither";

  const RunResult r =
      Remote({"ingest", "--json", bad_obj.string(), SynthPath("pony", "walk"), bad_drc.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr(bad_obj.string()));
  EXPECT_THAT(r.err, HasSubstr(bad_drc.string()));
  const json j = ParseJson(r);
  EXPECT_EQ(j["animations"].size(), 1u);
  EXPECT_EQ(j["failed"].size(), 2u);

  const RunResult health = Remote({"health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_THAT(health.out, HasSubstr("SERVING"));
  const RunResult list = Remote({"list", "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(ParseJson(list)["total_count"], 1);
}

TEST_F(RemoteCliTest, UploadOverTheServerLimitIsRefusedNamingTheFileAndTheCode) {
  StartServer({"--max-frames=8"});
  const std::string path = SynthPath("greyhound", "walk");
  const RunResult r = Remote({"ingest", path});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("ingest " + path));
  EXPECT_THAT(r.err, HasSubstr("RESOURCE_EXHAUSTED"));
  EXPECT_THAT(r.err, HasSubstr("--max-frames"));
  const RunResult health = Remote({"health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  const RunResult list = Remote({"list", "--json"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(ParseJson(list)["total_count"], 0);
}

// The analysis flags of an upload are the option table's entries the proto carries: each one
// given to `gallop ingest` is the option the server analysed with, as `gallop show` reports it.
TEST_F(RemoteCliTest, EveryAnalysisOptionGivenToIngestIsTheOneTheServerAnalysedWith) {
  StartServer();
  // A server started without --method runs the default preset: each value differs from it.
  const absl::StatusOr<MethodOptions> preset = MethodByName("default");
  ASSERT_THAT(preset, IsOk());
  std::vector<std::string> args = {"ingest", "--json", SynthPath("pony", "walk")};
  std::map<std::string, OptionValue> given;
  for (const AnalysisOptionField& f : AnalysisOptionFields()) {
    const OptionValue value = testing::NonDefaultValue(*f.spec, f.spec->get(*preset));
    ASSERT_NE(value, f.spec->get(*preset)) << f.spec->key;
    args.insert(args.end(), {"--" + f.spec->flag, FormatOptionValue(value)});
    given[f.spec->key] = value;
  }
  ASSERT_FALSE(given.empty());
  const RunResult ingest = Remote(args);
  ASSERT_EQ(ingest.exit_code, 0) << ingest.err;
  const std::string id = ParseJson(ingest)["animations"][0]["id"].dump();

  const RunResult show = Remote({"show", id, "--json"});
  ASSERT_EQ(show.exit_code, 0) << show.err;
  const json options = ParseJson(show)["analysis"]["options"];
  ASSERT_EQ(options.size(), given.size()) << options.dump();
  const RunResult text = Remote({"show", id});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  for (const auto& [key, value] : given) {
    SCOPED_TRACE(key);
    ASSERT_TRUE(options.contains(key)) << options.dump();
    std::visit([&options, &key](const auto& v) { EXPECT_EQ(options[key], json(v)); }, value);
    EXPECT_THAT(text.out, HasSubstr(key + " " + FormatOptionValue(value)));
  }
}

TEST_F(RemoteCliTest, IngestRefusesAnAnalysisOptionOutsideItsRangeBeforeAnyCall) {
  int refused = 0;
  for (const AnalysisOptionField& f : AnalysisOptionFields()) {
    const std::optional<OptionValue> outside = testing::OutOfRangeValue(*f.spec);
    if (!outside) continue;
    ++refused;
    const RunResult r =
        RunGallop(dir_.path(), {"ingest", SynthPath("pony", "walk"),
                                "--" + f.spec->flag + "=" + FormatOptionValue(*outside), "--server",
                                "127.0.0.1:1"});
    EXPECT_EQ(r.exit_code, 2) << f.spec->key << "\n" << r.err;
    EXPECT_THAT(r.err, HasSubstr(f.spec->key));
  }
  EXPECT_GT(refused, 0);
}

TEST_F(RemoteCliTest, UnreachableServerIsAnErrorSayingWhere) {
  // Port 1 (tcpmux) is not served on a test machine: the connection is refused at once.
  const RunResult r =
      RunGallop(dir_.path(), {"list", "--server", "127.0.0.1:1", "--timeout", "10"});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("127.0.0.1:1"));
  EXPECT_THAT(r.err, HasSubstr("UNAVAILABLE"));
  const RunResult health =
      RunGallop(dir_.path(), {"health", "--server", "127.0.0.1:1", "--timeout", "10"});
  EXPECT_EQ(health.exit_code, 1);
}

TEST_F(RemoteCliTest, UsageErrorsExitWithTwoBeforeAnyCall) {
  const std::string path = SynthPath("pony", "walk");
  const std::vector<std::vector<std::string>> cases = {
      {"query"},
      {"query", path, "--id", "3"},
      {"query", "--id", "3", "-k", "0"},
      {"query", "--id", "3", "--min-rho", "1.5"},
      {"query", "--id", "3", "--aligner", "fast"},
      {"ingest", "--name", "x", path, path},
      {"show", "0"},
      {"update", "0", "--name", "x"},
      {"update", "3", "--tag", "a", "--clear-tags"},
      {"list", "--view", "everything"},
      {"export", "3"},
      {"compare", path, "3"},
      {"compare", "3", "4", "--model", "m.bin"},
      {"train", "--out", "m.bin"},
      {"train", path},
      {"train", path, "--out", "m.bin", "--clusters", "4"},
  };
  for (const std::vector<std::string>& args : cases) {
    std::vector<std::string> with_server = args;
    with_server.insert(with_server.end(), {"--server", "127.0.0.1:1"});
    const RunResult r = RunGallop(dir_.path(), with_server);
    EXPECT_EQ(r.exit_code, 2) << ::testing::PrintToString(args) << "\n" << r.err;
  }
}

}  // namespace
}  // namespace gallop
