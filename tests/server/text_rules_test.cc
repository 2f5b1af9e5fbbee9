#include "server/text_rules.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

TEST(TextRulesTest, OrdinaryTextInAnyScriptPasses) {
  for (const char* text :
       {"horse-gallop", "galop \xC3\xA0 cheval", "\xE9\xA6\xAC", "emoji \xF0\x9F\x90\x8E", "a b"}) {
    EXPECT_THAT(CheckDisplayText("name", text, 256), IsOk()) << text;
  }
}

TEST(TextRulesTest, EachRuleNamesTheFieldAndTheOffset) {
  struct Case {
    std::string text;
    const char* message;
  };
  const Case cases[] = {
      {"", "name is 0 bytes, expected 1 to 8"},
      {"123456789", "name is 9 bytes, expected 1 to 8"},
      {std::string("a\0b", 3), "name holds the control character U+0000 at byte 1"},
      {"a\x7f", "control character U+007F at byte 1"},
      {"a\xC2\x85", "control character U+0085 at byte 1"},
      {"\xE2\x80\xAE"
       "abc",
       "bidirectional formatting character U+202E at byte 0"},
      {"x\xE2\x81\xA6", "bidirectional formatting character U+2066 at byte 1"},
      {"\xC0\xAF", "not valid UTF-8 at byte 0"},      // overlong '/'
      {"\xED\xA0\x80", "not valid UTF-8 at byte 0"},  // a surrogate
      {"ab\xE2\x80", "not valid UTF-8 at byte 2"},    // cut short
      {"   ", "name holds only white space or invisible characters"},
      {"\xE2\x80\x8B", "only white space or invisible"},  // zero-width space
  };
  for (const Case& c : cases) {
    const absl::Status s = CheckDisplayText("name", c.text, 8);
    EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument)) << c.message;
    EXPECT_THAT(s.message(), HasSubstr(c.message));
  }
}

}  // namespace
}  // namespace gallop::server
