// The one translation unit that compiles tinygltf (Debian libtinygltf-dev ships the header-only
// library), with the configuration of tinygltf.h. Image decoding and writing are left out: Gallop
// reads geometry and animation only, and gltf.cc installs an image callback that keeps no pixels.
// tinygltf's own Draco support is off (it indexes buffer views unchecked); gltf_draco.cc decodes
// KHR_draco_mesh_compression instead. JSON parsing uses the system nlohmann/json.
#define TINYGLTF_IMPLEMENTATION
#include "core/io/tinygltf.h"
