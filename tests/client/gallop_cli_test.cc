// Runs the real `gallop` binary as a subprocess (path from the GALLOP_CLI_BINARY compile
// definition) on tubes written to a temporary folder.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/io/draco_frames.h"
#include "core/io/file_util.h"
#include "core/io/mdd.h"
#include "core/io/obj.h"
#include "core/io/pc2.h"
#include "core/io/ply.h"
#include "core/method.h"
#include "core/synthetic/tube.h"
#include "tests/core/io/fbx_writer.h"
#include "tests/core/io/gltf_builder.h"
#include "tests/core/io/skinned_tube.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::HasSubstr;

using RunResult = testing::CommandResult;
using ::gallop::testing::IsOk;

std::string ReadText(const fs::path& path) { return testing::ReadTextFile(path); }

// Runs `gallop args...`, stdout captured through the pipe and stderr through a file in `scratch`.
RunResult RunGallop(const fs::path& scratch, const std::vector<std::string>& args) {
  return testing::RunCommand(GALLOP_CLI_BINARY, args, scratch, "");
}

// Key frames in a form that does not depend on triangle order (Draco's edgebreaker reorders
// triangles, which renumbers rigid nodes): frame range, sorted (kind, size) list, edge count.
std::string CanonicalKeyFrames(const nlohmann::json& report) {
  std::string out;
  for (const auto& kf : report["key_frames"]) {
    std::vector<std::string> nodes;
    for (const auto& node : kf["nodes"]) {
      nodes.push_back(node["kind"].get<std::string>() + ":" +
                      std::to_string(node["size"].get<int>()));
    }
    std::sort(nodes.begin(), nodes.end());
    out += std::to_string(kf["first_frame"].get<int>()) + "-" +
           std::to_string(kf["last_frame"].get<int>()) + " [";
    for (const auto& n : nodes) out += n + " ";
    out += "] edges " + std::to_string(kf["edges"].size()) + "\n";
  }
  return out;
}

class GallopCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { tube_ = new DeformingMesh(synthetic::Figure520Tube()); }
  static void TearDownTestSuite() {
    delete tube_;
    tube_ = nullptr;
  }
  static const DeformingMesh& tube() { return *tube_; }

  testing::TempDir dir_;

 private:
  static DeformingMesh* tube_;
};

DeformingMesh* GallopCliTest::tube_ = nullptr;

TEST_F(GallopCliTest, EveryInputFormGivesTheSameKeyFrames) {
  const fs::path pc2 = dir_.path() / "tube.pc2";
  const fs::path objdir = dir_.path() / "objdir";
  const fs::path drcdir = dir_.path() / "drcdir";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  ASSERT_THAT(WriteObjFolder(tube(), objdir), IsOk());
  ASSERT_THAT(WriteDracoFolder(tube(), drcdir), IsOk());

  const RunResult from_pc2 =
      RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json", pc2.string()});
  ASSERT_EQ(from_pc2.exit_code, 0) << from_pc2.err;
  const nlohmann::json reference = nlohmann::json::parse(from_pc2.out);
  ASSERT_EQ(reference["key_frames"].size(), 5u) << from_pc2.out;
  EXPECT_EQ(reference["frames"], 60);
  EXPECT_EQ(reference["triangles"], tube().num_triangles());

  const RunResult from_obj =
      RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json", objdir.string()});
  ASSERT_EQ(from_obj.exit_code, 0) << from_obj.err;
  const nlohmann::json obj = nlohmann::json::parse(from_obj.out);
  // Same triangle order as the OBJ + PC2 pair: the graphs match exactly.
  EXPECT_EQ(obj["key_frames"], reference["key_frames"]);

  // The MDD point cache and the PLY frames keep the triangle order too.
  const fs::path mdd = dir_.path() / "cache" / "tube.mdd";
  fs::create_directories(mdd.parent_path());
  ASSERT_THAT(WriteObjMdd(tube(), mdd), IsOk());
  const fs::path plydir = dir_.path() / "plydir";
  fs::create_directories(plydir);
  const std::vector<std::array<uint8_t, 3>> grey(tube().num_triangles(), {{9, 9, 9}});
  for (int p = 0; p < tube().num_frames(); ++p) {
    const PositionMatrix frame = tube().frame(p);
    ASSERT_THAT(WritePlyWithFaceColors(plydir / ("frame_" + std::to_string(p) + ".ply"), frame,
                                       tube().triangles(), grey),
                IsOk());
  }
  for (const fs::path& input : {mdd, plydir}) {
    const RunResult r =
        RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json", input.string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["key_frames"], reference["key_frames"]) << input;
  }

  const RunResult from_drc =
      RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json", drcdir.string()});
  ASSERT_EQ(from_drc.exit_code, 0) << from_drc.err;
  EXPECT_EQ(CanonicalKeyFrames(nlohmann::json::parse(from_drc.out)), CanonicalKeyFrames(reference));

  std::vector<std::string> list_args = {"analyze", "--method", "thesis", "--json"};
  for (int p = 0; p < tube().num_frames(); ++p) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04d.drc", p);
    list_args.push_back((drcdir / name).string());
  }
  const RunResult from_list = RunGallop(dir_.path(), list_args);
  ASSERT_EQ(from_list.exit_code, 0) << from_list.err;
  EXPECT_EQ(CanonicalKeyFrames(nlohmann::json::parse(from_list.out)),
            CanonicalKeyFrames(reference));
}

TEST_F(GallopCliTest, GltfInputGivesTheKeyFramesOfItsObjPc2AndNeedsAnAnimationWhenSeveral) {
  const DeformingMesh tube = testing::RoundedTo4096ths(GallopCliTest::tube());
  const fs::path pc2 = dir_.path() / "tube.pc2";
  ASSERT_THAT(WriteObjPc2(tube, pc2), IsOk());
  testing::GltfBuilder one = testing::MorphTargetFile(tube, 30, "bend");
  ASSERT_TRUE(one.Write(dir_.path() / "tube.glb", true));
  // The same clip, second of two in a .gltf with its buffer in tube2.bin.
  testing::GltfBuilder two = testing::MorphTargetFile(tube, 30, "bend");
  two.AddChannel(1, "idle", 0, "translation", {0, 1}, {0, 0, 0, 0, 0, 0});
  std::swap(two.model().animations[0], two.model().animations[1]);
  ASSERT_TRUE(two.Write(dir_.path() / "tube2.gltf", false));

  const RunResult reference =
      RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json", pc2.string()});
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const RunResult glb = RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json",
                                                (dir_.path() / "tube.glb").string()});
  ASSERT_EQ(glb.exit_code, 0) << glb.err;
  EXPECT_EQ(nlohmann::json::parse(glb.out)["key_frames"],
            nlohmann::json::parse(reference.out)["key_frames"]);
  EXPECT_EQ(nlohmann::json::parse(glb.out)["frames"], 60);

  const std::string gltf = (dir_.path() / "tube2.gltf").string();
  const RunResult unchosen = RunGallop(dir_.path(), {"analyze", "--json", gltf});
  EXPECT_EQ(unchosen.exit_code, 1);
  EXPECT_THAT(unchosen.err, HasSubstr("holds 2 animations (0 'idle', 1 'bend')"));
  for (const char* choice : {"bend", "1"}) {
    const RunResult chosen = RunGallop(
        dir_.path(), {"analyze", "--method", "thesis", "--json", "--animation", choice, gltf});
    ASSERT_EQ(chosen.exit_code, 0) << chosen.err;
    EXPECT_EQ(nlohmann::json::parse(chosen.out)["key_frames"],
              nlohmann::json::parse(reference.out)["key_frames"])
        << choice;
  }
  const RunResult sampled = RunGallop(
      dir_.path(), {"analyze", "--json", "--animation", "bend", "--sample-rate", "10", gltf});
  ASSERT_EQ(sampled.exit_code, 0) << sampled.err;
  EXPECT_EQ(nlohmann::json::parse(sampled.out)["frames"], 20);  // 0 .. 59/30 s every 0.1 s
  const RunResult missing = RunGallop(dir_.path(), {"analyze", "--animation", "walk", gltf});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, AllOf(HasSubstr(gltf), HasSubstr("no animation named 'walk'")));
}

TEST_F(GallopCliTest, FbxInputGivesTheKeyFramesOfTheGltfItWasExportedFrom) {
  testing::GltfBuilder model = testing::SkinFile(testing::MakeSkinnedTube());
  // glTF ignores a skinned node's transform; assimp's FBX exporter would bake it in.
  model.model().nodes[2].translation.clear();
  ASSERT_TRUE(model.Write(dir_.path() / "wave.glb", true));
  const absl::StatusOr<std::string> fbx = testing::FbxBytes(model);
  ASSERT_THAT(fbx, IsOk());
  const fs::path file = dir_.path() / "wave.fbx";
  ASSERT_THAT(WriteStringToFile(file, *fbx), IsOk());

  const RunResult glb = RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json",
                                                (dir_.path() / "wave.glb").string()});
  ASSERT_EQ(glb.exit_code, 0) << glb.err;
  const RunResult chosen = RunGallop(dir_.path(), {"analyze", "--method", "thesis", "--json",
                                                   "--animation", "wave", file.string()});
  ASSERT_EQ(chosen.exit_code, 0) << chosen.err;
  // The FBX numbers vertices in order of first use: compare in a form that ignores numbering.
  EXPECT_EQ(CanonicalKeyFrames(nlohmann::json::parse(chosen.out)),
            CanonicalKeyFrames(nlohmann::json::parse(glb.out)));
  EXPECT_EQ(nlohmann::json::parse(chosen.out)["frames"], 17);

  const RunResult missing =
      RunGallop(dir_.path(), {"analyze", "--animation", "walk", file.string()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, AllOf(HasSubstr(file.string()), HasSubstr("no animation named 'walk'")));
}

TEST_F(GallopCliTest, TextSummaryListsTheEvolvingGraph) {
  const fs::path pc2 = dir_.path() / "tube.pc2";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  const RunResult r = RunGallop(dir_.path(), {"analyze", "--method", "thesis", "-v", pc2.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Evolving graph: 5 key frames"));
  EXPECT_THAT(r.out, HasSubstr("Spatio-temporal segmentation (previous pose;"));
  EXPECT_THAT(r.out, HasSubstr("Timings (ms)"));
  // -v logs the stages even though stderr is a file here.
  EXPECT_THAT(r.err, HasSubstr("spatiotemporal"));
}

// Without --method, analyze runs what compare, rank and the server run (DefaultMethod), and a
// --method-option or analysis flag overrides one setting of it.
TEST_F(GallopCliTest, AnalyzeRunsTheDefaultMethodUnlessTold) {
  const fs::path pc2 = dir_.path() / "tube.pc2";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  const RunResult r = RunGallop(dir_.path(), {"analyze", "--json", pc2.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json options = nlohmann::json::parse(r.out)["options"];
  EXPECT_EQ(options["segment_reference"], "rest");
  EXPECT_EQ(options["surface_smoothing"],
            DefaultMethod().analysis.strain.surface_smoothing_iterations);

  const RunResult o =
      RunGallop(dir_.path(), {"analyze", "--json", "--method-option", "segment_reference=previous",
                              "--tau-s", "0.4", pc2.string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const nlohmann::json overridden = nlohmann::json::parse(o.out)["options"];
  EXPECT_EQ(overridden["segment_reference"], "previous");
  EXPECT_EQ(overridden["tau_s"], 0.4);
  EXPECT_EQ(overridden["surface_smoothing"], options["surface_smoothing"]);

  EXPECT_EQ(RunGallop(dir_.path(), {"analyze", "--method", "nope", pc2.string()}).exit_code, 2);
}

TEST_F(GallopCliTest, MissingInputExitsWithOneNamingThePath) {
  const std::string missing = (dir_.path() / "no-such-animation.obj").string();
  const RunResult r = RunGallop(dir_.path(), {"analyze", missing});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("no-such-animation.obj"));
  EXPECT_TRUE(r.out.empty());
}

TEST_F(GallopCliTest, CorruptPc2ExitsWithOneNamingTheFile) {
  const fs::path pc2 = dir_.path() / "broken.pc2";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  fs::resize_file(pc2, fs::file_size(pc2) - 7);  // truncated mid-frame
  const RunResult r = RunGallop(dir_.path(), {"analyze", "--json", pc2.string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.err, HasSubstr("broken.pc2"));
  EXPECT_TRUE(r.out.empty());
}

TEST_F(GallopCliTest, UsageErrorsExitWithTwo) {
  const fs::path pc2 = dir_.path() / "tube.pc2";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  EXPECT_EQ(RunGallop(dir_.path(), {"analyze", "--theta1", "1.5", pc2.string()}).exit_code, 2);
  EXPECT_EQ(RunGallop(dir_.path(), {"analyze", "--normalization", "cubic", pc2.string()}).exit_code,
            2);
  EXPECT_EQ(
      RunGallop(dir_.path(), {"analyze", "--fill-holes-fraction", "1", pc2.string()}).exit_code, 2);
  EXPECT_EQ(RunGallop(dir_.path(), {"frobnicate"}).exit_code, 2);
  EXPECT_EQ(RunGallop(dir_.path(), {"analyze"}).exit_code, 2);
  // Only known once the mesh is read: 60 frames have no frame 60.
  const RunResult r = RunGallop(dir_.path(), {"analyze", "--rest-frame", "60", pc2.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("rest_frame"));
}

TEST_F(GallopCliTest, VersionPrintsTheProjectVersion) {
  const RunResult r = RunGallop(dir_.path(), {"--version"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "gallop " GALLOP_PROJECT_VERSION "\n");
}

// The GOMP_SPINCOUNT values libgomp settled on, one per image that loaded it, in order
// (OMP_DISPLAY_ENV=verbose prints one block per image).
std::vector<std::string> SpinCounts(const std::string& err) {
  const std::string key = "GOMP_SPINCOUNT = '";
  std::vector<std::string> counts;
  for (size_t at = err.find(key); at != std::string::npos; at = err.find(key, at + 1)) {
    const size_t begin = at + key.size();
    counts.push_back(err.substr(begin, err.find('\'', begin) - begin));
  }
  return counts;
}

// The spin counts of `gallop analyze` of the tube and of `gallopd --version` run under the
// environment `prefix` sets.
struct OpenMpStarts {
  std::vector<std::string> analyze, server;
};
OpenMpStarts RunUnder(const std::string& prefix, const DeformingMesh& tube, const fs::path& dir) {
  const fs::path pc2 = dir / "tube.pc2";
  EXPECT_TRUE(WriteObjPc2(tube, pc2).ok());
  const std::string verbose = prefix + " OMP_DISPLAY_ENV=verbose";
  const RunResult analyze = testing::RunCommand(
      GALLOP_CLI_BINARY, {"analyze", "--method", "thesis", "--json", pc2.string()}, dir, verbose);
  EXPECT_EQ(analyze.exit_code, 0) << analyze.err;
  EXPECT_NO_THROW(nlohmann::json::parse(analyze.out));
  const RunResult server = testing::RunCommand(GALLOPD_PATH, {"--version"}, dir, verbose);
  EXPECT_EQ(server.exit_code, 0) << server.err;
  EXPECT_EQ(server.out, "gallopd " GALLOP_PROJECT_VERSION "\n");
  return {SpinCounts(analyze.err), SpinCounts(server.err)};
}

TEST_F(GallopCliTest, AnalysingCommandsAndTheServerWaitPassivelyForOpenMpWorkByDefault) {
  const std::string unset = "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT";
  const OpenMpStarts starts = RunUnder(unset, tube(), dir_.path());
  // libgomp's default in the first image, passive (no spinning) in the re-executed one.
  EXPECT_THAT(starts.analyze, ::testing::ElementsAre(::testing::Ne("0"), "0"));
  EXPECT_THAT(starts.server, ::testing::ElementsAre(::testing::Ne("0"), "0"));
  // A command that analyses nothing starts once.
  const RunResult version = testing::RunCommand(GALLOP_CLI_BINARY, {"--version"}, dir_.path(),
                                                unset + " OMP_DISPLAY_ENV=verbose");
  EXPECT_EQ(version.exit_code, 0) << version.err;
  EXPECT_THAT(SpinCounts(version.err), ::testing::ElementsAre(::testing::Ne("0")));
}

TEST_F(GallopCliTest, AnOpenMpWaitPolicyTheCallerChoseIsKept) {
  const OpenMpStarts starts =
      RunUnder("env -u GOMP_SPINCOUNT OMP_WAIT_POLICY=active", tube(), dir_.path());
  EXPECT_THAT(starts.analyze, ::testing::ElementsAre(::testing::Ne("0")));
  EXPECT_THAT(starts.server, ::testing::ElementsAre(::testing::Ne("0")));
}

TEST_F(GallopCliTest, PlyOutWritesOneColouredPlyPerKeyFrame) {
  const fs::path pc2 = dir_.path() / "tube.pc2";
  const fs::path plys = dir_.path() / "plys";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  const RunResult r =
      RunGallop(dir_.path(), {"analyze", "--json", "--ply-out", plys.string(), pc2.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = nlohmann::json::parse(r.out);
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(plys)) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), report["key_frames"].size());
  for (size_t k = 0; k < files.size(); ++k) {
    const auto& kf = report["key_frames"][k];
    char name[64];
    std::snprintf(name, sizeof name, "keyframe_%03zu_frames_%04d-%04d.ply", k,
                  kf["first_frame"].get<int>(), kf["last_frame"].get<int>());
    EXPECT_EQ(files[k].filename(), name);
    const std::string text = ReadText(files[k]);
    EXPECT_EQ(text.rfind("ply\n", 0), 0u) << files[k];
    EXPECT_THAT(text, HasSubstr("element face " + std::to_string(tube().num_triangles())));
    EXPECT_THAT(text, HasSubstr("element vertex " + std::to_string(tube().num_vertices())));
  }
}

TEST_F(GallopCliTest, CompletionScriptCompletesSubcommandsTheirFlagsAndGallopdsFlags) {
  const RunResult script = RunGallop(dir_.path(), {"completion", "bash"});
  ASSERT_EQ(script.exit_code, 0) << script.err;
  const fs::path file = dir_.path() / "completion.bash";
  std::ofstream(file) << script.out;
  // What bash's programmable completion does on TAB: set COMP_WORDS and call the function.
  const fs::path probe = dir_.path() / "probe.sh";
  std::ofstream(probe) << "source '" << file.string() << "'\n"
                       << "show() { COMP_WORDS=(\"$@\"); COMP_CWORD=$(($# - 1)); \"$f\";"
                          " echo \"${COMPREPLY[*]}\"; }\n"
                       << "f=_gallop show gallop an\n"
                       << "f=_gallop show gallop analyze --png\n"
                       << "f=_gallop show gallop query --exclude\n"
                       << "f=_gallop show gallop --vers\n"
                       << "f=_gallopd show '" << GALLOPD_PATH << "' --max-fr\n"
                       << "complete -p gallop gallopd\n";
  const RunResult r = testing::RunCommand("bash", {probe.string()}, dir_.path(), "");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out,
            "analyze\n--png-out\n--exclude-self\n--version\n--max-frames\n"
            "complete -o filenames -F _gallop gallop\n"
            "complete -o filenames -F _gallopd gallopd\n");
  EXPECT_EQ(RunGallop(dir_.path(), {"completion", "zsh"}).exit_code, 2);
}

TEST_F(GallopCliTest, PngOutWritesTheDissimilarityPicture) {
  const fs::path pc2 = dir_.path() / "tube.pc2";
  const fs::path png = dir_.path() / "ds.png";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  const RunResult r = RunGallop(dir_.path(), {"analyze", "--png-out", png.string(), pc2.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = ReadText(png);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
}

TEST_F(GallopCliTest, SynthWritesAnimationsThatAnalyzeReads) {
  const fs::path out = dir_.path() / "syn";
  const RunResult synth =
      RunGallop(dir_.path(), {"synth", "--out", out.string(), "--format", "drc", "--frames", "6",
                              "--bodies", "pony", "--motions", "walk,stand"});
  ASSERT_EQ(synth.exit_code, 0) << synth.err;
  EXPECT_THAT(synth.out, HasSubstr("pony-walk-syn"));
  EXPECT_THAT(synth.out, HasSubstr("pony-stand-syn"));
  EXPECT_THAT(synth.out, HasSubstr("tube-figure-5-20"));
  EXPECT_THAT(synth.out, HasSubstr("tube-figure-5-22"));
  int drc_files = 0;
  for (const auto& entry : fs::directory_iterator(out / "pony-walk-syn")) {
    drc_files += entry.path().extension() == ".drc";
  }
  EXPECT_EQ(drc_files, 6);

  const RunResult walk =
      RunGallop(dir_.path(), {"analyze", "--json", (out / "pony-walk-syn").string()});
  ASSERT_EQ(walk.exit_code, 0) << walk.err;
  EXPECT_EQ(nlohmann::json::parse(walk.out)["frames"], 6);
  // Standing still: no voxel is deformed, one key frame holding the whole body as one rigid node.
  const RunResult stand =
      RunGallop(dir_.path(), {"analyze", "--json", (out / "pony-stand-syn").string()});
  ASSERT_EQ(stand.exit_code, 0) << stand.err;
  const nlohmann::json still = nlohmann::json::parse(stand.out);
  ASSERT_EQ(still["key_frames"].size(), 1u);
  ASSERT_EQ(still["key_frames"][0]["nodes"].size(), 1u);
  EXPECT_EQ(still["key_frames"][0]["nodes"][0]["kind"], "rigid");
}

TEST_F(GallopCliTest, SynthRejectsUnknownNamesWithTwo) {
  const fs::path out = dir_.path() / "syn";
  const RunResult body =
      RunGallop(dir_.path(), {"synth", "--out", out.string(), "--bodies", "unicorn"});
  EXPECT_EQ(body.exit_code, 2);
  EXPECT_THAT(body.err, HasSubstr("unicorn"));
  const RunResult motion =
      RunGallop(dir_.path(), {"synth", "--out", out.string(), "--motions", "moonwalk"});
  EXPECT_EQ(motion.exit_code, 2);
  EXPECT_THAT(motion.err, HasSubstr("moonwalk"));
}

TEST_F(GallopCliTest, BriefPrintsOneRowNamedAfterTheFile) {
  const fs::path pc2 = dir_.path() / "tube520.pc2";
  ASSERT_THAT(WriteObjPc2(tube(), pc2), IsOk());
  const RunResult r =
      RunGallop(dir_.path(), {"analyze", "--brief", "--brief-header", pc2.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("keyframes"));
  EXPECT_THAT(r.out, HasSubstr("tube520"));
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2);
}

}  // namespace
}  // namespace gallop
