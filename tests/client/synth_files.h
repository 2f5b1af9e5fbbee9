// The two bending tubes and pony-{walk,head-nod} (16 frames) of `gallop synth`, written once per
// test program as NAME.obj + NAME.pc2 into a temporary folder that is removed at exit.
#ifndef GALLOP_TESTS_CLIENT_SYNTH_FILES_H_
#define GALLOP_TESTS_CLIENT_SYNTH_FILES_H_

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "client/synth_command.h"
#include "tests/test_support.h"

namespace gallop::client {

class Files {
 public:
  // A function-local object, so the folder is removed at exit.
  static const Files& Get() {
    static const Files files;
    return files;
  }
  std::string Path(const std::string& name) const { return (dir_.path() / name).string() + ".obj"; }
  std::string dir() const { return dir_.path().string(); }

 private:
  Files() {
    SynthFlags flags;
    flags.out = dir_.path().string();
    flags.frames = 16;
    flags.bodies = {"pony"};
    flags.motions = {"walk", "head-nod"};
    std::ostringstream ignored;
    const absl::Status s = RunSynth(flags, ignored);
    EXPECT_THAT(s, ::gallop::testing::IsOk());
  }
  testing::TempDir dir_;
};

}  // namespace gallop::client

#endif  // GALLOP_TESTS_CLIENT_SYNTH_FILES_H_
