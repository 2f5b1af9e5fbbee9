// tinygltf as every unit of the project includes it: with image decoding and writing compiled
// out. The macros change the inline defaults of tinygltf::TinyGLTF, so every includer must see the
// same ones as tinygltf_impl.cc (which compiles the library); include this, never <tiny_gltf.h>.
#ifndef GALLOP_CORE_IO_TINYGLTF_H_
#define GALLOP_CORE_IO_TINYGLTF_H_

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#endif  // GALLOP_CORE_IO_TINYGLTF_H_
