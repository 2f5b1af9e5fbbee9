// The flags that say how an input holding animation clips (glTF, FBX) becomes frames, shared by
// every command that reads animations: analyze, compare, rank, train, ingest and query.
#ifndef GALLOP_CLIENT_INPUT_FLAGS_H_
#define GALLOP_CLIENT_INPUT_FLAGS_H_

#include <CLI/App.hpp>

#include "core/io/read_options.h"

namespace gallop::client {

// Registers --animation NAME|INDEX and --sample-rate FPS on `cmd`, bound to `options` (which must
// outlive parsing). Both only affect .gltf/.glb and .fbx inputs
// (docs/formats.md#gltf, docs/formats.md#fbx).
void AddInputFlags(CLI::App* cmd, DeformingMeshReadOptions& options);

}  // namespace gallop::client

#endif  // GALLOP_CLIENT_INPUT_FLAGS_H_
