// The stored-animation commands: `gallop list` (ListAnimations, every page), `gallop show ID`
// (GetAnimation + GetAnalysis), `gallop update ID` (UpdateAnimation), `gallop delete ID...`
// (DeleteAnimation) and `gallop export ID DIR` (ExportAnimation into DIR/frame_0000.drc ...).
#ifndef GALLOP_CLIENT_REMOTE_ANIMATION_COMMANDS_H_
#define GALLOP_CLIENT_REMOTE_ANIMATION_COMMANDS_H_

#include <CLI/App.hpp>
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/remote/connection.h"
#include "gallop/v1/gallop.pb.h"

namespace gallop::client {

struct ListFlags {
  RemoteFlags remote;
  // Only animations carrying every one of these tags.
  std::vector<std::string> tags;
  // {"animations": [...], "total_count": N} (proto_json.h AnimationToJson per animation).
  bool json = false;
  // ListAnimationsRequest.view: BASIC leaves four summary counts 0, FULL fills every field.
  v1::AnimationView view = v1::ANIMATION_VIEW_BASIC;
};

struct UpdateFlags {
  RemoteFlags remote;
  int64_t id = 0;
  // The new name; nullopt keeps the stored one.
  std::optional<std::string> name;
  // The new tags, replacing the stored ones, when non-empty or clear_tags.
  std::vector<std::string> tags;
  bool clear_tags = false;
  // The updated animation as JSON (AnimationToJson).
  bool json = false;
};

struct ShowFlags {
  RemoteFlags remote;
  int64_t id = 0;
  // {"animation": {...}, "analysis": {...}} (AnimationToJson, AnalysisToJson).
  bool json = false;
};

struct DeleteFlags {
  RemoteFlags remote;
  std::vector<int64_t> ids;
};

struct ExportFlags {
  RemoteFlags remote;
  int64_t id = 0;
  // Created if missing; must not hold .drc files already.
  std::string dir;
  bool quiet = false;
};

// Each registers its subcommand on `app`, bound to `flags` (which must outlive parsing).
CLI::App* AddListCommand(CLI::App& app, ListFlags& flags);
CLI::App* AddShowCommand(CLI::App& app, ShowFlags& flags);
CLI::App* AddUpdateCommand(CLI::App& app, UpdateFlags& flags);
CLI::App* AddDeleteCommand(CLI::App& app, DeleteFlags& flags);
CLI::App* AddExportCommand(CLI::App& app, ExportFlags& flags);

// A table of the stored animations (id, name, tags, frames, triangles, key frames, size,
// created) in ascending id order, then the count.
absl::Status RunList(const ListFlags& flags, std::ostream& out);
// Metadata, analysis summary, temporal and spatio-temporal segments and the evolving graph
// (one line per key frame: frames, label, nodes, edges) of one animation. NOT_FOUND for an
// unknown id.
absl::Status RunShow(const ShowFlags& flags, std::ostream& out);
// Sends one UpdateAnimation with the fields the flags set in its mask (name with --name, tags
// with --tag or --clear-tags) and prints the animation as it is now. INVALID_ARGUMENT before
// any call when no flag names a field or --tag meets --clear-tags.
absl::Status RunUpdate(const UpdateFlags& flags, std::ostream& out);
// Deletes each id in order, printing one line per deletion; stops at the first error.
absl::Status RunDelete(const DeleteFlags& flags, std::ostream& out);
// Writes the stored Draco frames, byte for byte, to DIR/frame_<4 digits>.drc; `gallop ingest
// DIR` uploads them again (and gets the same id back). FAILED_PRECONDITION when DIR already
// holds .drc files; I/O errors name the file; on any error the frames written so far are
// removed again. Progress on `err`.
absl::Status RunExport(const ExportFlags& flags, std::ostream& out, std::ostream& err);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_REMOTE_ANIMATION_COMMANDS_H_
