// The real `gallop` binary against a real gallopd that authenticates callers: the token given by
// --token-file or $GALLOP_TOKEN, the messages without one or with too small a role, and mutual
// TLS with --tls-ca/--tls-client-cert/--tls-client-key (certificates made by the openssl
// command line through tests/server/gallopd_harness.h).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr char kWriterToken[] = "cli-writer-token-3b9f0d2e";
constexpr char kReaderToken[] = "cli-reader-token-7a1c5e84";

// `gallop args...` with GALLOP_SERVER and GALLOP_TOKEN unset unless `environment` sets them
// ("GALLOP_TOKEN=...").
testing::CommandResult RunGallop(const fs::path& scratch, const std::vector<std::string>& args,
                                 const std::string& environment = "") {
  return testing::RunCommand(GALLOP_CLI_BINARY, args, scratch,
                             "env -u GALLOP_SERVER -u GALLOP_TOKEN " + environment);
}

class RemoteAuthCliTest : public ::testing::Test {
 protected:
  void TearDown() override {
    if (server_ != nullptr) {
      if (HasFailure()) std::cerr << "gallopd log:\n" << server_->Log();
      EXPECT_EQ(server_->Stop(), 0);
    }
  }

  // A token file line made by `gallopd --hash-token`.
  std::string Line(const std::string& token, const std::string& name, const std::string& role) {
    const testing::CommandResult r =
        testing::RunCommand(GALLOPD_PATH, {"--hash-token", name, role}, dir_.path(),
                            "printf '%s' " + testing::ShellQuote(token) + " |");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out;
  }

  fs::path WriteFile(const std::string& name, const std::string& contents) {
    const fs::path path = dir_.path() / name;
    std::ofstream(path) << contents;
    return path;
  }

  void Start(testing::GallopdOptions options) {
    options.db = (dir_.path() / "gallop.db").string();
    std::string error;
    server_ = testing::GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
  }

  void StartWithTokens() {
    const fs::path tokens = WriteFile(
        "tokens.txt", Line(kWriterToken, "wes", "writer") + Line(kReaderToken, "alice", "reader"));
    testing::GallopdOptions options;
    options.args = {"--token-file", tokens.string()};
    Start(options);
  }

  // `gallop synth` output: one small OBJ sequence to ingest.
  std::string SynthAnimation() {
    const testing::CommandResult synth =
        RunGallop(dir_.path(), {"synth", "--out", (dir_.path() / "syn").string(), "--frames", "8",
                                "--bodies", "pony", "--motions", "walk", "--no-tubes"});
    EXPECT_EQ(synth.exit_code, 0) << synth.err;
    return (dir_.path() / "syn" / "pony-walk-syn.obj").string();
  }

  testing::TempDir dir_;
  std::unique_ptr<testing::GallopdProcess> server_;
};

TEST_F(RemoteAuthCliTest, TokenFromFileOrEnvironmentIsSentAndItsAbsenceIsNamed) {
  StartWithTokens();
  const std::string server = server_->address();

  const testing::CommandResult none = RunGallop(dir_.path(), {"list", "--server", server});
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_THAT(none.err, HasSubstr("UNAUTHENTICATED"));
  EXPECT_THAT(none.err, HasSubstr("--token-file or $GALLOP_TOKEN"));

  const fs::path token_file = WriteFile("writer.token", std::string(kWriterToken) + "\n");
  const testing::CommandResult from_file =
      RunGallop(dir_.path(), {"list", "--server", server, "--token-file", token_file.string()});
  EXPECT_EQ(from_file.exit_code, 0) << from_file.err;

  const testing::CommandResult from_env =
      RunGallop(dir_.path(), {"ingest", "--server", server, SynthAnimation()},
                "GALLOP_TOKEN=" + std::string(kWriterToken));
  EXPECT_EQ(from_env.exit_code, 0) << from_env.err;
  EXPECT_THAT(server_->Log(), HasSubstr("caller=wes"));

  const testing::CommandResult wrong =
      RunGallop(dir_.path(), {"list", "--server", server}, "GALLOP_TOKEN=not-the-right-token");
  EXPECT_EQ(wrong.exit_code, 1);
  EXPECT_THAT(wrong.err, HasSubstr("unknown bearer token"));
  EXPECT_THAT(wrong.err, HasSubstr("UNAUTHENTICATED"));

  const testing::CommandResult reader_delete =
      RunGallop(dir_.path(), {"delete", "--server", server, "1"},
                "GALLOP_TOKEN=" + std::string(kReaderToken));
  EXPECT_EQ(reader_delete.exit_code, 1);
  EXPECT_THAT(reader_delete.err, HasSubstr("PERMISSION_DENIED"));
  EXPECT_THAT(reader_delete.err, HasSubstr("'alice' has role reader"));

  const testing::CommandResult missing =
      RunGallop(dir_.path(), {"list", "--server", server, "--token-file", "/nonexistent/token"});
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_THAT(missing.err, HasSubstr("--token-file /nonexistent/token: cannot open"));
}

TEST_F(RemoteAuthCliTest, ClientCertificateFlagsAuthenticateOverMutualTls) {
  testing::TestCertificate ca, server_cert, carol;
  std::string error;
  ASSERT_TRUE(testing::MakeTestCa(dir_.path(), "cli-test-ca", &ca, &error)) << error;
  ASSERT_TRUE(testing::IssueTestCertificate(ca, dir_.path(), "localhost", &server_cert, &error))
      << error;
  ASSERT_TRUE(testing::IssueTestCertificate(ca, dir_.path(), "carol", &carol, &error)) << error;
  testing::GallopdOptions options;
  options.args = {"--tls-cert",      server_cert.cert_path.string(),
                  "--tls-key",       server_cert.key_path.string(),
                  "--tls-client-ca", ca.cert_path.string()};
  options.tls_root_pem = ca.cert_pem;
  options.identity = testing::ClientIdentity{"", carol.cert_pem, carol.key_pem};
  Start(options);
  // The certificate names localhost, so the client dials that name.
  const std::string server =
      "localhost:" + server_->address().substr(server_->address().rfind(':') + 1);

  const testing::CommandResult with_cert =
      RunGallop(dir_.path(),
                {"list", "--server", server, "--tls-ca", ca.cert_path.string(), "--tls-client-cert",
                 carol.cert_path.string(), "--tls-client-key", carol.key_path.string()});
  EXPECT_EQ(with_cert.exit_code, 0) << with_cert.err;
  EXPECT_THAT(server_->Log(), HasSubstr("caller=carol"));

  const testing::CommandResult without_cert =
      RunGallop(dir_.path(), {"list", "--server", server, "--tls-ca", ca.cert_path.string()});
  EXPECT_EQ(without_cert.exit_code, 1);
  EXPECT_THAT(without_cert.err, HasSubstr("UNAVAILABLE"));

  const testing::CommandResult lone_cert = RunGallop(
      dir_.path(), {"list", "--server", server, "--tls-client-cert", carol.cert_path.string()});
  EXPECT_NE(lone_cert.exit_code, 0);
  EXPECT_THAT(lone_cert.err, HasSubstr("--tls-client-cert and --tls-client-key must be given"));
}

}  // namespace
}  // namespace gallop
