#include "server/logging.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

namespace gallop::server {
namespace {

TEST(LoggingTest, JsonEscapeMakesAnyMessageAValidJsonString) {
  const std::string message = "frame 3: \"bad\" path C:\\x\n\tnext\x01 end";
  const std::string escaped = JsonEscape(message);
  EXPECT_EQ(escaped, "frame 3: \\\"bad\\\" path C:\\\\x\\n\\tnext\\u0001 end");
  // A JSON parser reads back the message itself.
  EXPECT_EQ(nlohmann::json::parse("\"" + escaped + "\"").get<std::string>(), message);
  EXPECT_EQ(JsonEscape(""), "");
  EXPECT_EQ(JsonEscape("plain words"), "plain words");
  EXPECT_EQ(JsonEscape("caf\xC3\xA9"), "caf\xC3\xA9");  // UTF-8 stays as it is
}

TEST(LoggingTest, JsonEscapeReplacesBytesThatAreNotUtf8) {
  const std::string escaped = JsonEscape("name \xFF\xFE.obj");
  EXPECT_EQ(escaped, "name \xEF\xBF\xBD\xEF\xBF\xBD.obj");
  EXPECT_NO_THROW(nlohmann::json::parse("\"" + escaped + "\""));
}

}  // namespace
}  // namespace gallop::server
