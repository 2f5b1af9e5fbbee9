#include "core/synthetic/library.h"

#include <gtest/gtest.h>

#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "tests/test_support.h"

namespace gallop::synthetic {
namespace {

using ::gallop::testing::IsOk;

bool SamePositions(const DeformingMesh& a, const DeformingMesh& b) {
  return a.positions().size() == b.positions().size() &&
         std::memcmp(a.positions().data(), b.positions().data(),
                     a.positions().size() * sizeof(float)) == 0;
}

TEST(LibraryTest, DefaultLibraryHoldsEveryBodyTimesEveryMotion) {
  const std::vector<SyntheticAnimation> library = GenerateSyntheticLibrary();
  const std::vector<BodyShape> bodies = StandardBodies();
  const std::vector<Motion> motions = AllMotions();
  ASSERT_EQ(library.size(), bodies.size() * motions.size());
  std::set<std::string> names;
  for (size_t b = 0; b < bodies.size(); ++b) {
    for (size_t m = 0; m < motions.size(); ++m) {
      const SyntheticAnimation& entry = library[b * motions.size() + m];
      EXPECT_EQ(entry.body, bodies[b].name);
      EXPECT_EQ(entry.motion, motions[m]);
      EXPECT_EQ(entry.name, bodies[b].name + "-" + std::string(MotionName(motions[m])) + "-syn");
      EXPECT_EQ(entry.mesh.num_frames(), 48);
      names.insert(entry.name);
      // One body, one topology, whatever the motion.
      const DeformingMesh& first = library[b * motions.size()].mesh;
      EXPECT_EQ(entry.mesh.triangles(), first.triangles());
    }
  }
  EXPECT_EQ(names.size(), library.size());
  EXPECT_TRUE(names.count("horse-gallop-syn"));
  EXPECT_TRUE(names.count("greyhound-walk-syn"));
}

TEST(LibraryTest, EntriesEqualTheQuadrupedsTheyName) {
  LibraryOptions options;
  options.frames = 10;
  options.seed = 5;
  options.bodies = {"dachshund"};
  options.motions = {Motion::kJump};
  const std::vector<SyntheticAnimation> library = GenerateSyntheticLibrary(options);
  ASSERT_EQ(library.size(), 1u);
  QuadrupedOptions quadruped;
  quadruped.frames = 10;
  quadruped.seed = 5;
  const absl::StatusOr<DeformingMesh> direct =
      GenerateQuadruped(*FindStandardBody("dachshund"), Motion::kJump, quadruped);
  ASSERT_THAT(direct, IsOk());
  EXPECT_TRUE(SamePositions(library[0].mesh, *direct));
  EXPECT_EQ(library[0].mesh.triangles(), direct->triangles());
}

TEST(LibraryTest, FiltersKeepTheRequestedOrderAndSkipUnknownBodies) {
  LibraryOptions options;
  options.frames = 4;
  options.bodies = {"giraffe", "unicorn", "pony"};
  options.motions = {Motion::kStand, Motion::kWalk};
  const std::vector<SyntheticAnimation> library = GenerateSyntheticLibrary(options);
  std::vector<std::string> names;
  for (const SyntheticAnimation& entry : library) names.push_back(entry.name);
  EXPECT_EQ(names, (std::vector<std::string>{"giraffe-stand-syn", "giraffe-walk-syn",
                                             "pony-stand-syn", "pony-walk-syn"}));
}

TEST(LibraryTest, GenerationIsDeterministicAndFollowsTheSeed) {
  LibraryOptions options;
  options.frames = 6;
  options.motions = {Motion::kTrot, Motion::kHeadNod};
  const std::vector<SyntheticAnimation> a = GenerateSyntheticLibrary(options);
  const std::vector<SyntheticAnimation> b = GenerateSyntheticLibrary(options);
  options.seed = 9;
  const std::vector<SyntheticAnimation> c = GenerateSyntheticLibrary(options);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(SamePositions(a[i].mesh, b[i].mesh)) << a[i].name;
    EXPECT_FALSE(SamePositions(a[i].mesh, c[i].mesh)) << a[i].name;
  }
}

}  // namespace
}  // namespace gallop::synthetic
