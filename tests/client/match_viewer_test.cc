// Tests of the match viewer's writer (client/match_viewer.h) and of `gallop rank --html-out`
// (client/rank_command.h), in process, on the bending tubes and two small synthetic quadrupeds: the
// data the page gets must be the analysis's (frame counts, matched ranges, positions, colours).
#include "client/match_viewer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/escaping.h"
#include "client/rank_command.h"
#include "core/io/file_util.h"
#include "core/io/read_any.h"
#include "tests/client/synth_files.h"
#include "tests/test_support.h"

namespace gallop::client {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(MatchViewerTest, SpreadFramesHitsBothEndsAscendingWithoutRepeats) {
  EXPECT_THAT(SpreadFrames({3, 13}, 6), ElementsAre(3, 5, 7, 9, 11, 13));
  EXPECT_THAT(SpreadFrames({0, 4}, 100), ElementsAre(0, 1, 2, 3, 4));
  EXPECT_THAT(SpreadFrames({7, 7}, 5), ElementsAre(7));
  EXPECT_THAT(SpreadFrames({2, 9}, 1), ElementsAre(2));
  const std::vector<int> many = SpreadFrames({0, 999}, kMaxShownFrames);
  ASSERT_EQ(many.size(), static_cast<size_t>(kMaxShownFrames));
  EXPECT_EQ(many.front(), 0);
  EXPECT_EQ(many.back(), 999);
  for (size_t i = 1; i < many.size(); ++i) EXPECT_LT(many[i - 1], many[i]);
}

TEST(MatchViewerTest, LargeMeshesShipFewerFramesButAlwaysOne) {
  EXPECT_EQ(MaxShownFrames(1000), kMaxShownFrames);
  const int big = MaxShownFrames(200000);
  EXPECT_LT(big, kMaxShownFrames);
  EXPECT_LE(int64_t{big} * 200000 * 3 * 4, kShownPositionBytes);
  EXPECT_EQ(MaxShownFrames(100000000), 1);
}

// window.GALLOP_MATCHES of a written matches.js.
nlohmann::json ReadPageData(const std::filesystem::path& dir) {
  absl::StatusOr<std::string> text = ReadFileToString(dir / "matches.js");
  EXPECT_THAT(text, IsOk());
  const std::string prefix = "window.GALLOP_MATCHES = ";
  EXPECT_EQ(text->rfind(prefix, 0), 0u);
  const size_t end = text->rfind(';');
  return nlohmann::json::parse(text->substr(prefix.size(), end - prefix.size()));
}

std::string Unbase64(const nlohmann::json& field) {
  std::string bytes;
  EXPECT_TRUE(absl::Base64Unescape(field.get<std::string>(), &bytes));
  return bytes;
}

// The page's data for one animation holds the mesh's own frames, triangles and colours.
void ExpectAnimationMatchesMesh(const nlohmann::json& a, const std::string& path) {
  SCOPED_TRACE(path);
  absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(path);
  ASSERT_THAT(mesh, IsOk());
  EXPECT_EQ(a["name"], path);
  EXPECT_EQ(a["frames"], mesh->num_frames());
  EXPECT_EQ(a["vertices"], mesh->num_vertices());
  EXPECT_EQ(a["triangles"], mesh->num_triangles());
  EXPECT_EQ(Unbase64(a["triangle_indices"]).size(),
            static_cast<size_t>(mesh->num_triangles()) * 3 * 4);
  const std::vector<int> shown = a["shown_frames"].get<std::vector<int>>();
  ASSERT_FALSE(shown.empty());
  const std::string positions = Unbase64(a["positions"]);
  const size_t frame_bytes = static_cast<size_t>(mesh->num_vertices()) * 3 * sizeof(float);
  ASSERT_EQ(positions.size(), shown.size() * frame_bytes);
  for (size_t i = 0; i < shown.size(); ++i) {
    ASSERT_LT(shown[i], mesh->num_frames());
    EXPECT_EQ(
        std::memcmp(positions.data() + i * frame_bytes,
                    mesh->positions().data() + shown[i] * frame_bytes / sizeof(float), frame_bytes),
        0)
        << "frame " << shown[i];
  }
  ASSERT_FALSE(a["key_frames"].empty());
  for (const nlohmann::json& kf : a["key_frames"]) {
    EXPECT_EQ(Unbase64(kf["colors"]).size(), static_cast<size_t>(mesh->num_triangles()) * 3);
    EXPECT_LE(kf["first"].get<int>(), kf["last"].get<int>());
  }
}

TEST(MatchViewerTest, RankHtmlOutWritesThePageWithTheRankingsFramesAndRanges) {
  testing::TempDir out;
  RankFlags flags;
  flags.query = Files::Get().Path("pony-walk-syn");
  flags.corpus = {Files::Get().dir()};
  flags.method.method = "graphs";
  flags.method.quiet = true;
  flags.json = true;
  flags.html_out = (out.path() / "view").string();
  std::ostringstream json_out, log;
  ASSERT_THAT(RunRank(flags, json_out, log), IsOk()) << log.str();
  const nlohmann::json ranking = nlohmann::json::parse(json_out.str());

  for (const char* file : {"index.html", "match_viewer.js", "three.js", "matches.js"}) {
    EXPECT_TRUE(std::filesystem::is_regular_file(out.path() / "view" / file)) << file;
  }
  absl::StatusOr<std::string> html = ReadFileToString(out.path() / "view" / "index.html");
  ASSERT_THAT(html, IsOk());
  EXPECT_THAT(*html, HasSubstr("<script src=\"matches.js\"></script>"));

  const nlohmann::json page = ReadPageData(out.path() / "view");
  ExpectAnimationMatchesMesh(page["query"], flags.query);
  ASSERT_EQ(page["matches"].size(), ranking["results"].size());
  for (size_t i = 0; i < page["matches"].size(); ++i) {
    const nlohmann::json& m = page["matches"][i];
    const nlohmann::json& r = ranking["results"][i];
    EXPECT_EQ(m["rank"], i + 1);
    EXPECT_DOUBLE_EQ(m["score"].get<double>(), r["score"].get<double>());
    EXPECT_DOUBLE_EQ(m["rho"].get<double>(), r["rho"].get<double>());
    EXPECT_TRUE(m["e_value"].is_null());  // offline ranks have no E-values
    ASSERT_EQ(m["matched_frames"].size(), r["matched_frames"].size());
    for (size_t b = 0; b < m["matched_frames"].size(); ++b) {
      EXPECT_EQ(m["matched_frames"][b]["query"], r["matched_frames"][b]["a"]);
      EXPECT_EQ(m["matched_frames"][b]["match"], r["matched_frames"][b]["b"]);
    }
    ExpectAnimationMatchesMesh(m["animation"], r["path"].get<std::string>());
  }
  // The query itself ranks first, matched frame for frame: all 16 frames are shipped.
  EXPECT_EQ(page["matches"][0]["animation"]["name"], flags.query);
  EXPECT_EQ(page["query"]["shown_frames"].size(), 16u);
}

TEST(MatchViewerTest, AMatchedRangeOutsideTheAnimationIsAnErrorNamingIt) {
  absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(Files::Get().Path("pony-head-nod-syn"));
  ASSERT_THAT(mesh, IsOk());
  MatchViewerPage page;
  page.query = {"query.obj", &*mesh, {}};
  ViewerMatch m;
  m.rank = 1;
  m.matched_frames = {{FrameRange{0, 3}, FrameRange{10, 16}}};  // 16 frames: 0-15
  m.animation = {"head-nod.obj", &*mesh, {}};
  page.matches.push_back(m);
  EXPECT_THAT(MatchViewerData(page).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("head-nod.obj")));
}

TEST(MatchViewerTest, KeyFrameColoursThatDoNotFitTheMeshAreAnError) {
  absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(Files::Get().Path("pony-head-nod-syn"));
  ASSERT_THAT(mesh, IsOk());
  MatchViewerPage page;
  page.query = {"query.obj", &*mesh, {ViewerKeyFrame{{0, 15}, std::vector<FaceColor>(3)}}};
  EXPECT_THAT(MatchViewerData(page).status(),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("query.obj: key frame 0")));
}

TEST(MatchViewerTest, OnlyTheFirstTwelveMatchesGetPanels) {
  absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(Files::Get().Path("pony-head-nod-syn"));
  ASSERT_THAT(mesh, IsOk());
  MatchViewerPage page;
  page.query = {"query.obj", &*mesh, {}};
  for (int i = 0; i < kMaxMatchPanels + 3; ++i) {
    ViewerMatch m;
    m.rank = i + 1;
    m.animation = {"match.obj", &*mesh, {}};
    page.matches.push_back(m);
  }
  absl::StatusOr<nlohmann::ordered_json> data = MatchViewerData(page);
  ASSERT_THAT(data, IsOk());
  EXPECT_EQ((*data)["matches"].size(), static_cast<size_t>(kMaxMatchPanels));
  // Nothing matched: every frame of the query is shown, in grey (no key frames).
  EXPECT_EQ((*data)["query"]["shown_frames"].size(), 16u);
  EXPECT_TRUE((*data)["query"]["key_frames"].empty());
}

}  // namespace
}  // namespace gallop::client
