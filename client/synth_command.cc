#include "client/synth_command.h"

#include <CLI/CLI.hpp>
#include <filesystem>
#include <map>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "client/command_status.h"
#include "core/io/draco_frames.h"
#include "core/io/obj.h"
#include "core/io/pc2.h"
#include "core/status_macros.h"
#include "core/synthetic/library.h"
#include "core/synthetic/quadruped.h"
#include "core/synthetic/tube.h"

namespace gallop::client {
namespace {

namespace fs = std::filesystem;

absl::StatusOr<fs::path> WriteAnimation(const DeformingMesh& mesh, const std::string& name,
                                        const fs::path& out, SynthFormat format) {
  switch (format) {
    case SynthFormat::kObjPc2: {
      const fs::path path = out / (name + ".obj");
      GALLOP_RETURN_IF_ERROR(WriteObjPc2(mesh, path));
      return path;
    }
    case SynthFormat::kDrc: {
      const fs::path path = out / name;
      GALLOP_RETURN_IF_ERROR(WriteDracoFolder(mesh, path));
      return path;
    }
    case SynthFormat::kObjDir: {
      const fs::path path = out / name;
      GALLOP_RETURN_IF_ERROR(WriteObjFolder(mesh, path));
      return path;
    }
  }
  return absl::InternalError("unknown synth format");
}

}  // namespace

CLI::App* AddSynthCommand(CLI::App& app, SynthFlags& flags) {
  CLI::App* cmd = app.add_subcommand(
      "synth", "Write the synthetic library (skinned quadrupeds) and the two bending tubes");
  cmd->add_option("--out", flags.out, "Folder to write into (created if missing)")
      ->required()
      ->type_name("DIR");
  const std::map<std::string, SynthFormat> formats = {{"objpc2", SynthFormat::kObjPc2},
                                                      {"drc", SynthFormat::kDrc},
                                                      {"objdir", SynthFormat::kObjDir}};
  cmd->add_option("--format", flags.format,
                  "objpc2: NAME.obj + NAME.pc2; drc: NAME/frame_NNNN.drc; objdir: "
                  "NAME/frame_NNNN.obj")
      ->transform(CLI::CheckedTransformer(formats, CLI::ignore_case))
      ->default_str("objpc2");
  cmd->add_option("--frames", flags.frames, "Frames per quadruped animation")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  cmd->add_option("--cycles", flags.cycles, "Gait cycles per quadruped animation")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--seed", flags.seed, "Variation seed shared by the quadruped animations")
      ->capture_default_str();
  cmd->add_option("--bodies", flags.bodies, "Comma-separated body names (default: all)")
      ->delimiter(',')
      ->type_name("NAMES");
  cmd->add_option("--motions", flags.motions, "Comma-separated motion names (default: all)")
      ->delimiter(',')
      ->type_name("NAMES");
  cmd->add_flag("--no-tubes", flags.no_tubes, "Leave out the two bending tubes");
  return cmd;
}

absl::Status RunSynth(const SynthFlags& flags, std::ostream& out) {
  synthetic::LibraryOptions library;
  library.frames = flags.frames;
  library.cycles = flags.cycles;
  library.seed = flags.seed;
  for (const std::string& body : flags.bodies) {
    if (!synthetic::FindStandardBody(body).has_value()) {
      std::vector<std::string> known;
      for (const synthetic::BodyShape& b : synthetic::StandardBodies()) known.push_back(b.name);
      return UsageError(
          absl::StrCat("synth: unknown body '", body, "'; known: ", absl::StrJoin(known, ", ")));
    }
    library.bodies.push_back(body);
  }
  for (const std::string& name : flags.motions) {
    const std::optional<synthetic::Motion> motion = synthetic::MotionFromName(name);
    if (!motion.has_value()) {
      std::vector<std::string> known;
      for (synthetic::Motion m : synthetic::AllMotions()) {
        known.emplace_back(synthetic::MotionName(m));
      }
      return UsageError(
          absl::StrCat("synth: unknown motion '", name, "'; known: ", absl::StrJoin(known, ", ")));
    }
    library.motions.push_back(*motion);
  }

  const fs::path dir(flags.out);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("synth: cannot create folder ", dir.string(), ": ", ec.message()));
  }

  auto write = [&](const DeformingMesh& mesh, const std::string& name) -> absl::Status {
    GALLOP_ASSIGN_OR_RETURN(const fs::path path, WriteAnimation(mesh, name, dir, flags.format));
    out << absl::StrFormat("%-28s %5d frames %6d vertices %6d triangles  %s\n", name,
                           mesh.num_frames(), mesh.num_vertices(), mesh.num_triangles(),
                           path.string());
    out.flush();
    return absl::OkStatus();
  };

  if (!flags.no_tubes) {
    GALLOP_RETURN_IF_ERROR(write(synthetic::Figure520Tube(), kTube520Name));
    GALLOP_RETURN_IF_ERROR(write(synthetic::Figure522Tube(), kTube522Name));
  }
  const std::vector<synthetic::SyntheticAnimation> animations =
      synthetic::GenerateSyntheticLibrary(library);
  for (const synthetic::SyntheticAnimation& a : animations) {
    GALLOP_RETURN_IF_ERROR(write(a.mesh, a.name));
  }
  // The library skips a body whose rig fails to build rather than failing as a whole; a user
  // asking for it must hear about it.
  const size_t expected =
      (flags.bodies.empty() ? synthetic::StandardBodies().size() : flags.bodies.size()) *
      (flags.motions.empty() ? synthetic::AllMotions().size() : flags.motions.size());
  if (animations.size() != expected) {
    return absl::InternalError(absl::StrCat("synth: the library generated ", animations.size(),
                                            " of the ", expected, " animations asked for"));
  }
  return absl::OkStatus();
}

}  // namespace gallop::client
