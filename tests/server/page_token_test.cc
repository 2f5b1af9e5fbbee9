#include "server/page_token.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "core/status_util.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

const std::vector<std::string> kNoTags;

TEST(PageTokenTest, TokensRoundTripTheLastIdOfThePage) {
  const std::vector<std::string> tags = {"gallop", "horse"};
  for (int64_t id : {int64_t{1}, int64_t{35}, int64_t{36}, int64_t{123456789},
                     std::numeric_limits<int64_t>::max()}) {
    for (const std::vector<std::string>* filter : {&kNoTags, &tags}) {
      const std::string token = PageTokenFor(id, *filter);
      absl::StatusOr<int64_t> back = AfterIdFromPageToken(token, *filter);
      ASSERT_THAT(back, IsOk()) << id;
      EXPECT_EQ(*back, id);
      // URL- and file-name-safe, no padding.
      EXPECT_EQ(token.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                        "0123456789-_"),
                std::string::npos)
          << token;
    }
  }
  EXPECT_EQ(*AfterIdFromPageToken("", kNoTags), 0);
}

TEST(PageTokenTest, ATokenOfAnotherFilterIsRefusedNamingPageToken) {
  const std::string token = PageTokenFor(42, {"horse"});
  for (const std::vector<std::string>& other : std::vector<std::vector<std::string>>{
           {}, {"camel"}, {"horse", "walk"}, {"hors"}, {"h", "orse"}}) {
    const absl::Status status = AfterIdFromPageToken(token, other).status();
    EXPECT_THAT(status,
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("other required_tags")))
        << other.size();
    EXPECT_THAT(StatusFields(status), ElementsAre("page_token"));
  }
}

TEST(PageTokenTest, GarbageAndOldStyleTokensAreRefusedNamingPageToken) {
  const std::string good = PageTokenFor(42, kNoTags);
  std::string flipped_version = good;
  flipped_version[0] = flipped_version[0] == 'A' ? 'B' : 'A';
  for (const std::string& bad :
       {std::string("a1"), std::string("not-a-token"), good.substr(1), good + "A", good + "=",
        flipped_version, std::string(good.size(), '_'), std::string(good.size(), 'A'),
        std::string(4096, 'x'), std::string("AQAAAAAAAAAA\xff\x00", 14)}) {
    const absl::Status status = AfterIdFromPageToken(bad, kNoTags).status();
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kInvalidArgument)) << bad;
    EXPECT_THAT(StatusFields(status), ElementsAre("page_token")) << bad;
  }
}

}  // namespace
}  // namespace gallop::server
