#include "server/auth.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <CLI/CLI.hpp>
#include <set>
#include <string>

#include "gallop/v1/gallop.pb.h"
#include "server/auth_flags.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// SHA-256("abc") from FIPS 180-2, appendix B.1.
constexpr char kAbcSha256[] = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";

std::string Hash(char digit) { return std::string(64, digit); }

TEST(AuthTest, RoleNamesRoundTripAndUnknownNamesAreRefused) {
  for (Role role : {Role::kReader, Role::kWriter, Role::kAdmin}) {
    EXPECT_EQ(ParseRole(RoleName(role)).value(), role);
  }
  EXPECT_THAT(ParseRole("Admin"), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ParseRole(""), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST(AuthTest, RoleTableGivesEachRpcItsRole) {
  const std::pair<const char*, Role> expected[] = {
      {"Query", Role::kReader},           {"Compare", Role::kReader},
      {"GetAnimation", Role::kReader},    {"ListAnimations", Role::kReader},
      {"GetAnalysis", Role::kReader},     {"ExportAnimation", Role::kReader},
      {"GetModel", Role::kReader},        {"Ingest", Role::kWriter},
      {"UpdateAnimation", Role::kWriter}, {"DeleteAnimation", Role::kAdmin},
      {"TrainModel", Role::kAdmin},
  };
  for (const auto& [rpc, role] : expected) {
    ASSERT_THAT(RequiredRole(rpc), IsOk()) << rpc;
    EXPECT_EQ(*RequiredRole(rpc), role) << rpc;
  }
  EXPECT_THAT(RequiredRole("Shutdown"), StatusIs(absl::StatusCode::kNotFound));
}

TEST(AuthTest, EveryRpcOfTheServiceHasARole) {
  const google::protobuf::ServiceDescriptor* service =
      v1::IngestRequest::descriptor()->file()->FindServiceByName("Motion");
  ASSERT_NE(service, nullptr);
  ASSERT_EQ(service->method_count(), 11);
  for (int m = 0; m < service->method_count(); ++m) {
    EXPECT_THAT(RequiredRole(service->method(m)->name()), IsOk()) << service->method(m)->name();
  }
}

TEST(AuthTest, TokenLineHoldsTheSha256OfTheToken) {
  EXPECT_THAT(TokenLine("abc", "alice", Role::kReader).status().message(),
              HasSubstr("token has 3 characters, expected 16..4096"));
  const std::string token = "abcdefghijklmnopqrstuvwxyz";
  const absl::StatusOr<std::string> line = TokenLine(token, "alice", Role::kWriter);
  ASSERT_THAT(line, IsOk());
  const absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(*line, "t");
  ASSERT_THAT(entries, IsOk());
  EXPECT_EQ(entries->at(0).hash, HashToken(token));
  EXPECT_EQ(entries->at(0).name, "alice");
  EXPECT_EQ(entries->at(0).role, Role::kWriter);
  EXPECT_EQ(ParseTokenFile(std::string(kAbcSha256) + " x reader", "t")->at(0).hash,
            HashToken("abc"));
  EXPECT_FALSE(TokenLine(token, "two words", Role::kReader).ok());
  EXPECT_FALSE(TokenLine("sixteen chars ok but a space", "alice", Role::kReader).ok());
}

TEST(AuthTest, TokenFileSkipsCommentsAndBlankLinesAndAcceptsUppercaseHex) {
  const std::string file = "# callers\n\n  \t\n" + Hash('a') + " alice reader\n" + "\t" +
                           Hash('B') + "\tbob\tadmin  \r\n# end\n";
  const absl::StatusOr<std::vector<TokenEntry>> entries = ParseTokenFile(file, "tokens");
  ASSERT_THAT(entries, IsOk());
  ASSERT_EQ(entries->size(), 2u);
  EXPECT_EQ((*entries)[0].name, "alice");
  EXPECT_EQ((*entries)[0].hash[0], 0xaa);
  EXPECT_EQ((*entries)[1].name, "bob");
  EXPECT_EQ((*entries)[1].role, Role::kAdmin);
  EXPECT_EQ((*entries)[1].hash[31], 0xbb);
}

TEST(AuthTest, MalformedTokenLinesNameFileLineAndField) {
  const struct {
    std::string contents;
    std::string message;
  } cases[] = {
      {"# x\n" + Hash('a') + " alice", "f:2: 2 fields, expected 3: HASH NAME ROLE"},
      {Hash('a') + " alice reader extra", "f:1: 4 fields, expected 3"},
      {"abc alice reader", "f:1: HASH has 3 characters, expected 64 hex digits"},
      {Hash('g') + " alice reader", "f:1: HASH holds a character that is not a hex digit"},
      {Hash('a') + " " + std::string(65, 'n') + " reader",
       "f:1: NAME has 65 characters, expected 1..64"},
      {Hash('a') + " al\x01ice reader", "f:1: NAME holds character 1"},
      {Hash('a') + " alice root", "f:1: ROLE is 'root', expected reader, writer or admin"},
      {Hash('a') + " alice reader\n" + Hash('A') + " bob admin",
       "f:2: HASH repeats an earlier line's"},
      {"# only comments\n\n", "f: no token lines"},
  };
  for (const auto& c : cases) {
    const absl::Status status = ParseTokenFile(c.contents, "f").status();
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kInvalidArgument)) << c.contents;
    EXPECT_THAT(status.message(), HasSubstr(c.message)) << c.contents;
  }
  EXPECT_THAT(ReadTokenFile("/nonexistent/tokens"), StatusIs(absl::StatusCode::kNotFound));
}

TEST(AuthTest, FindTokenMatchesOnlyTheExactToken) {
  const std::string a = "token-a-0123456789", b = "token-b-0123456789";
  std::vector<TokenEntry> entries = {{HashToken(a), "alice", Role::kReader},
                                     {HashToken(b), "bob", Role::kAdmin}};
  ASSERT_NE(FindToken(entries, b), nullptr);
  EXPECT_EQ(FindToken(entries, b)->name, "bob");
  EXPECT_EQ(FindToken(entries, a)->name, "alice");
  EXPECT_EQ(FindToken(entries, a + " "), nullptr);
  EXPECT_EQ(FindToken(entries, "token-a-012345678"), nullptr);
  EXPECT_EQ(FindToken({}, a), nullptr);
}

TEST(AuthTest, LoopbackAddressesAreTheOnlyOnesThatNeedNoCredentials) {
  for (const char* local : {"127.0.0.1:50051", "127.8.9.10:0", "localhost:1", "LocalHost:1",
                            "[::1]:50051", "[::ffff:127.0.0.1]:1", "unix:/run/gallop.sock"}) {
    EXPECT_TRUE(IsLoopbackListenAddress(local)) << local;
  }
  for (const char* exposed : {"0.0.0.0:50051", "[::]:50051", ":50051", "10.0.0.1:1", "128.0.0.1:1",
                              "gallop.example.com:1", "[::2]:1", "localhost.evil:1"}) {
    EXPECT_FALSE(IsLoopbackListenAddress(exposed)) << exposed;
  }
}

TEST(AuthTest, ListenExposureNamesTheMissingFlags) {
  ServerOptions o;
  o.listen = "0.0.0.0:50051";
  EXPECT_THAT(CheckListenExposure(o).message(),
              HasSubstr("add --tls-cert and --tls-key, and --token-file or --tls-client-ca"));
  o.tls_cert = "c.pem";
  o.tls_key = "k.pem";
  EXPECT_THAT(CheckListenExposure(o).message(), HasSubstr("add --token-file or --tls-client-ca"));
  o.token_file = "tokens";
  EXPECT_THAT(CheckListenExposure(o), IsOk());
  o.token_file.clear();
  o.tls_client_ca = "ca.pem";
  EXPECT_THAT(CheckListenExposure(o), IsOk());
  ServerOptions insecure;
  insecure.listen = "0.0.0.0:50051";
  insecure.insecure = true;
  EXPECT_THAT(CheckListenExposure(insecure), IsOk());
  EXPECT_THAT(CheckListenExposure(ServerOptions()), IsOk());  // the default listens on loopback
}

TEST(AuthTest, AuthFlagsAreValidatedByName) {
  ServerOptions o;
  o.tls_client_ca = "ca.pem";
  EXPECT_THAT(ValidateAuthFlags(o).message(), HasSubstr("--tls-client-ca needs --tls-cert"));
  o.tls_cert = "c.pem";
  o.tls_key = "k.pem";
  o.tls_client_role = "root";
  EXPECT_THAT(ValidateAuthFlags(o).message(), HasSubstr("--tls-client-role is 'root'"));
  o.tls_client_role = "writer";
  ASSERT_THAT(ValidateAuthFlags(o), IsOk());
  const AuthOptions auth = AuthOptionsFromFlags(o);
  EXPECT_TRUE(auth.client_certificates);
  EXPECT_EQ(auth.client_certificate_role, Role::kWriter);
  EXPECT_TRUE(AuthenticatesCallers(o));
  EXPECT_EQ(DescribeAuthentication(o),
            "callers need a client certificate (health and reflection stay open)");
  o.token_file = "tokens";
  EXPECT_EQ(DescribeAuthentication(o),
            "callers need a token of tokens and a client certificate (health and reflection stay "
            "open)");
  EXPECT_FALSE(AuthenticatesCallers(ServerOptions()));
}

// The container image sets GALLOP_INSECURE=true instead of passing --insecure (deploy/Dockerfile).
TEST(AuthTest, AuthFlagsReadTheirEnvironmentVariables) {
  setenv("GALLOP_INSECURE", "true", 1);
  setenv("GALLOP_TOKEN_FILE", "/etc/gallop/tokens", 1);
  ServerOptions o;
  CLI::App app;
  AddServerFlags(&app, &o);
  const char* argv[] = {"gallopd", "--tls-client-role", "admin"};
  ASSERT_NO_THROW(app.parse(3, argv));
  unsetenv("GALLOP_INSECURE");
  unsetenv("GALLOP_TOKEN_FILE");
  EXPECT_TRUE(o.insecure);
  EXPECT_EQ(o.token_file, "/etc/gallop/tokens");
  EXPECT_EQ(o.tls_client_role, "admin");
  EXPECT_TRUE(o.hash_token.empty());
}

}  // namespace
}  // namespace gallop::server
