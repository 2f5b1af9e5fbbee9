// Integration tests of gallopd's authentication: the real binary with a token file made by its
// own --hash-token, certificates made by the openssl command line, and calls through the
// generated stubs presenting no, wrong and right credentials. Servers listen on loopback except
// in the one test of the non-loopback rule, which listens on 0.0.0.0:0 and dials 127.0.0.1.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

constexpr char kReaderToken[] = "reader-token-5f0c2a9e71d4";
constexpr char kWriterToken[] = "writer-token-c81b6e03a2f7";
constexpr char kAdminToken[] = "admin-token-9d3e4b7a1c05f";

ClientIdentity Token(const std::string& token) { return ClientIdentity{token, "", ""}; }

// `gallopd --hash-token NAME ROLE` with `token` on stdin.
CommandResult HashToken(const std::filesystem::path& scratch, const std::string& token,
                        const std::string& name, const std::string& role) {
  return RunCommand(GALLOPD_PATH, {"--hash-token", name, role}, scratch,
                    "printf '%s\\n' " + ShellQuote(token) + " |");
}

grpc::Status ListAnimations(v1::Motion::Stub& stub) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::ListAnimationsRequest request;
  v1::ListAnimationsResponse response;
  return stub.ListAnimations(&context, request, &response);
}

grpc::Status DeleteAnimation(v1::Motion::Stub& stub, int64_t id) {
  grpc::ClientContext context;
  v1::DeleteAnimationRequest request;
  request.set_id(id);
  v1::DeleteAnimationResponse response;
  return stub.DeleteAnimation(&context, request, &response);
}

grpc::Status RenameAnimation(v1::Motion::Stub& stub, int64_t id, const std::string& name) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  v1::UpdateAnimationRequest request;
  request.mutable_animation()->set_id(id);
  request.mutable_animation()->set_name(name);
  request.mutable_update_mask()->add_paths("name");
  v1::Animation response;
  return stub.UpdateAnimation(&context, request, &response);
}

// TrainModel to its end, again while an automatic training holds it (ABORTED).
grpc::Status TrainModel(v1::Motion::Stub& stub) {
  v1::TrainModelRequest request;
  request.set_num_clusters(2);
  return TrainModelToEnd(stub, request);
}

grpc::Status Ingest(v1::Motion::Stub& stub, int index, int64_t* id = nullptr) {
  const SyntheticUpload& u = SmallLibrary()[index];
  v1::IngestResponse response;
  const grpc::Status status = IngestFrames(stub, u.name, {u.body}, u.frames, &response);
  if (id != nullptr) *id = response.animation_id();
  return status;
}

class GallopdAuthTest : public ::testing::Test {
 protected:
  void TearDown() override {
    if (server_ != nullptr) {
      if (HasFailure() || getenv("GALLOPD_TEST_LOG")) std::cerr << server_->Log();
      EXPECT_EQ(server_->Stop(), 0);
    }
  }

  // The token file line of `token`, made by the real `gallopd --hash-token`.
  std::string Line(const std::string& token, const std::string& name, const std::string& role) {
    const CommandResult r = HashToken(dir_.path(), token, name, role);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out;
  }

  void WriteTokens(const std::string& contents) {
    std::ofstream(token_file()) << "# callers of the test server\n\n" << contents;
  }

  void WriteDefaultTokens() {
    WriteTokens(Line(kReaderToken, "alice", "reader") + Line(kWriterToken, "wes", "writer") +
                Line(kAdminToken, "root", "admin"));
  }

  void Start(GallopdOptions options) {
    options.db = (dir_.path() / "gallop.db").string();
    std::string error;
    server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
  }

  void StartWithTokens(std::vector<std::string> args = {}) {
    GallopdOptions options;
    options.args = {"--token-file", token_file().string()};
    options.args.insert(options.args.end(), args.begin(), args.end());
    Start(options);
  }

  // Waits until the server's log holds `text` (a reload is asynchronous to the test).
  bool WaitForLog(const std::string& text) {
    for (int i = 0; i < 200; ++i) {
      if (server_->Log().find(text) != std::string::npos) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    return false;
  }

  std::filesystem::path token_file() const { return dir_.path() / "tokens.txt"; }

  TempDir dir_;
  std::unique_ptr<GallopdProcess> server_;
};

TEST_F(GallopdAuthTest, HashTokenPrintsTheSha256LineOfTheTokenOnStdin) {
  const CommandResult r = HashToken(dir_.path(), kReaderToken, "alice", "reader");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::regex_match(r.out, std::regex("[0-9a-f]{64} alice reader\n"))) << r.out;
  // The hash is SHA-256 of the token without its newline, as openssl computes it.
  const CommandResult sha = RunCommand("openssl", {"dgst", "-sha256", "-r"}, dir_.path(),
                                       "printf '%s' " + ShellQuote(kReaderToken) + " |");
  ASSERT_EQ(sha.exit_code, 0) << sha.err;
  EXPECT_EQ(r.out.substr(0, 64), sha.out.substr(0, 64));

  const CommandResult bad_role = HashToken(dir_.path(), kReaderToken, "alice", "root");
  EXPECT_EQ(bad_role.exit_code, 1);
  EXPECT_NE(bad_role.err.find("ROLE is 'root'"), std::string::npos) << bad_role.err;
  const CommandResult short_token = HashToken(dir_.path(), "abc", "alice", "reader");
  EXPECT_EQ(short_token.exit_code, 1);
  EXPECT_NE(short_token.err.find("token has 3 characters"), std::string::npos) << short_token.err;
}

TEST_F(GallopdAuthTest, CallsWithoutAValidTokenAreUnauthenticatedAndHealthStaysOpen) {
  WriteDefaultTokens();
  StartWithTokens();
  const grpc::Status none = ListAnimations(*server_->NewStub());
  EXPECT_EQ(none.error_code(), grpc::UNAUTHENTICATED) << none.error_message();
  EXPECT_NE(none.error_message().find("no authorization metadata"), std::string::npos);
  const grpc::Status wrong = ListAnimations(*server_->NewStub(Token("not-a-token-of-this-server")));
  EXPECT_EQ(wrong.error_code(), grpc::UNAUTHENTICATED) << wrong.error_message();
  EXPECT_NE(wrong.error_message().find("unknown bearer token"), std::string::npos);
  EXPECT_EQ(ErrorInfoOf(none).reason(), "INVALID_CREDENTIALS");
  EXPECT_EQ(ErrorInfoOf(wrong).reason(), "INVALID_CREDENTIALS");
  // A streaming rpc is refused before its frames are read: nothing is stored.
  EXPECT_EQ(Ingest(*server_->NewStub(), 0).error_code(), grpc::UNAUTHENTICATED);
  EXPECT_EQ(CountRowsReadOnly(dir_.path() / "gallop.db")["animations"], 0);

  EXPECT_EQ(server_->Health(ClientIdentity{}), 1);
  EXPECT_FALSE(server_->ReflectedServices().empty());
  EXPECT_THAT(ListAnimations(*server_->NewStub(Token(kReaderToken))), IsOk());
  // The refusal is logged with the peer, as no caller is known.
  EXPECT_NE(server_->Log().find("ListAnimations UNAUTHENTICATED caller=? peer="),
            std::string::npos);
}

TEST_F(GallopdAuthTest, EachRoleMayCallItsRpcsAndIsDeniedTheOthersByName) {
  WriteDefaultTokens();
  StartWithTokens({"--min-train-animations=3", "--retrain-factor=0"});
  const auto reader = server_->NewStub(Token(kReaderToken));
  const auto writer = server_->NewStub(Token(kWriterToken));
  const auto admin = server_->NewStub(Token(kAdminToken));

  const grpc::Status reader_ingest = Ingest(*reader, 0);
  EXPECT_EQ(reader_ingest.error_code(), grpc::PERMISSION_DENIED);
  EXPECT_EQ(reader_ingest.error_message(),
            "caller 'alice' has role reader, which may not call Ingest (needs writer)");
  EXPECT_EQ(ErrorInfoOf(reader_ingest).reason(), "ROLE_TOO_LOW");
  EXPECT_EQ(ErrorInfoOf(reader_ingest).metadata().at("needed_role"), "writer");
  EXPECT_EQ(CountRowsReadOnly(dir_.path() / "gallop.db")["animations"], 0);

  std::vector<int64_t> ids(3);
  for (int i = 0; i < 3; ++i) ASSERT_THAT(Ingest(*writer, i, &ids[i]), IsOk());
  EXPECT_THAT(ListAnimations(*reader), IsOk());
  const grpc::Status reader_update = RenameAnimation(*reader, ids[1], "renamed");
  EXPECT_EQ(reader_update.error_code(), grpc::PERMISSION_DENIED);
  EXPECT_NE(reader_update.error_message().find("UpdateAnimation (needs writer)"), std::string::npos)
      << reader_update.error_message();
  const grpc::Status writer_update = RenameAnimation(*writer, ids[1], "renamed");
  EXPECT_THAT(writer_update, IsOk());
  const grpc::Status writer_delete = DeleteAnimation(*writer, ids[0]);
  EXPECT_EQ(writer_delete.error_code(), grpc::PERMISSION_DENIED);
  EXPECT_NE(writer_delete.error_message().find("'wes' has role writer"), std::string::npos);
  EXPECT_NE(writer_delete.error_message().find("DeleteAnimation (needs admin)"), std::string::npos);
  const grpc::Status writer_train = TrainModel(*writer);
  EXPECT_EQ(writer_train.error_code(), grpc::PERMISSION_DENIED) << writer_train.error_message();
  EXPECT_EQ(CountRowsReadOnly(dir_.path() / "gallop.db")["animations"], 3);

  const grpc::Status admin_train = TrainModel(*admin);
  EXPECT_THAT(admin_train, IsOk());
  EXPECT_THAT(DeleteAnimation(*admin, ids[0]), IsOk());
  EXPECT_EQ(CountRowsReadOnly(dir_.path() / "gallop.db")["animations"], 2);
}

TEST_F(GallopdAuthTest, RequestLogNamesTheCaller) {
  WriteDefaultTokens();
  StartWithTokens();
  ASSERT_THAT(ListAnimations(*server_->NewStub(Token(kReaderToken))), IsOk());
  ASSERT_THAT(Ingest(*server_->NewStub(Token(kWriterToken)), 0), IsOk());
  EXPECT_TRUE(
      std::regex_search(server_->Log(), std::regex("ListAnimations OK [0-9.]+ ms caller=alice")))
      << server_->Log();
  EXPECT_TRUE(std::regex_search(server_->Log(), std::regex("Ingest OK [0-9.]+ ms caller=wes")))
      << server_->Log();
  EXPECT_EQ(server_->Stop(), 0);

  // Without authentication the caller is "-".
  server_.reset();
  Start(GallopdOptions());
  ASSERT_THAT(ListAnimations(*server_->NewStub()), IsOk());
  EXPECT_TRUE(
      std::regex_search(server_->Log(), std::regex("ListAnimations OK [0-9.]+ ms caller=-")))
      << server_->Log();
}

TEST_F(GallopdAuthTest, SighupReloadAddsAndRemovesTokensAndABadFileKeepsTheOldOnes) {
  WriteTokens(Line(kReaderToken, "alice", "reader"));
  StartWithTokens();
  ASSERT_THAT(ListAnimations(*server_->NewStub(Token(kReaderToken))), IsOk());
  ASSERT_EQ(ListAnimations(*server_->NewStub(Token(kWriterToken))).error_code(),
            grpc::UNAUTHENTICATED);

  WriteTokens(Line(kWriterToken, "wes", "writer"));
  ASSERT_EQ(kill(server_->pid(), SIGHUP), 0);
  ASSERT_TRUE(WaitForLog("reloaded (1 tokens)")) << server_->Log();
  EXPECT_EQ(ListAnimations(*server_->NewStub(Token(kReaderToken))).error_code(),
            grpc::UNAUTHENTICATED);
  EXPECT_THAT(ListAnimations(*server_->NewStub(Token(kWriterToken))), IsOk());

  WriteTokens(Line(kReaderToken, "alice", "reader") + "0123 bob writer\n");
  ASSERT_EQ(kill(server_->pid(), SIGHUP), 0);
  ASSERT_TRUE(WaitForLog("the 1 tokens loaded before stay in force")) << server_->Log();
  EXPECT_NE(server_->Log().find("tokens.txt:4: HASH has 4 characters"), std::string::npos);
  EXPECT_THAT(ListAnimations(*server_->NewStub(Token(kWriterToken))), IsOk());
  EXPECT_EQ(ListAnimations(*server_->NewStub(Token(kReaderToken))).error_code(),
            grpc::UNAUTHENTICATED);
}

TEST_F(GallopdAuthTest, MalformedTokenFileRefusesToStartNamingFileLineAndField) {
  std::string bad_role = Line(kWriterToken, "wes", "writer");
  bad_role.replace(bad_role.find("writer"), 6, "root");
  WriteTokens(Line(kReaderToken, "alice", "reader") + bad_role);
  const CommandResult r = RunCommand(
      GALLOPD_PATH,
      {"--listen", "127.0.0.1:0", "--db", ":memory:", "--token-file", token_file().string()},
      dir_.path(), "timeout 60");
  EXPECT_EQ(r.exit_code, 1);
  // Lines 1 and 2 are the comment and the blank line WriteTokens puts first.
  EXPECT_NE(
      r.err.find(token_file().string() + ":4: ROLE is 'root', expected reader, writer or admin"),
      std::string::npos)
      << r.err;
  EXPECT_EQ(r.out.find("listening"), std::string::npos);

  const CommandResult missing =
      RunCommand(GALLOPD_PATH,
                 {"--listen", "127.0.0.1:0", "--db", ":memory:", "--token-file",
                  (dir_.path() / "absent.txt").string()},
                 dir_.path(), "timeout 60");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("absent.txt: cannot open"), std::string::npos) << missing.err;
}

TEST_F(GallopdAuthTest, MutualTlsAdmitsOnlyClientsWithACertificateOfTheGivenCa) {
  TestCertificate ca, server, carol, other_ca, mallory;
  std::string error;
  ASSERT_TRUE(MakeTestCa(dir_.path(), "gallop-test-ca", &ca, &error)) << error;
  ASSERT_TRUE(IssueTestCertificate(ca, dir_.path(), "localhost", &server, &error)) << error;
  ASSERT_TRUE(IssueTestCertificate(ca, dir_.path(), "carol", &carol, &error)) << error;
  ASSERT_TRUE(MakeTestCa(dir_.path(), "other-ca", &other_ca, &error)) << error;
  ASSERT_TRUE(IssueTestCertificate(other_ca, dir_.path(), "mallory", &mallory, &error)) << error;

  GallopdOptions options;
  options.args = {"--tls-cert",      server.cert_path.string(),
                  "--tls-key",       server.key_path.string(),
                  "--tls-client-ca", ca.cert_path.string()};
  options.tls_root_pem = ca.cert_pem;
  options.identity = ClientIdentity{"", carol.cert_pem, carol.key_pem};
  Start(options);

  EXPECT_THAT(ListAnimations(*server_->NewStub()), IsOk());
  // Known by certificate only: the default role, reader.
  const grpc::Status ingest = Ingest(*server_->NewStub(), 0);
  EXPECT_EQ(ingest.error_code(), grpc::PERMISSION_DENIED);
  EXPECT_NE(ingest.error_message().find("'carol' has role reader"), std::string::npos);
  EXPECT_TRUE(
      std::regex_search(server_->Log(), std::regex("ListAnimations OK [0-9.]+ ms caller=carol")))
      << server_->Log();

  // Without a certificate, or with one of another CA, the handshake fails.
  EXPECT_EQ(ListAnimations(*server_->NewStub(ClientIdentity{})).error_code(), grpc::UNAVAILABLE);
  EXPECT_EQ(ListAnimations(*server_->NewStub(ClientIdentity{"", mallory.cert_pem, mallory.key_pem}))
                .error_code(),
            grpc::UNAVAILABLE);
  EXPECT_EQ(server_->Stop(), 0);

  // With a token file too, the token names the caller and decides the role.
  server_.reset();
  WriteDefaultTokens();
  options.args.insert(options.args.end(), {"--token-file", token_file().string()});
  options.identity.bearer_token = kWriterToken;
  Start(options);
  EXPECT_THAT(Ingest(*server_->NewStub(), 0), IsOk());
  EXPECT_TRUE(std::regex_search(server_->Log(), std::regex("Ingest OK [0-9.]+ ms caller=wes")));
  ClientIdentity certificate_only = options.identity;
  certificate_only.bearer_token.clear();
  EXPECT_EQ(ListAnimations(*server_->NewStub(certificate_only)).error_code(),
            grpc::UNAUTHENTICATED);
}

TEST_F(GallopdAuthTest, NonLoopbackListenNeedsTlsAndCallerCredentialsOrInsecure) {
  // `timeout`: a server that wrongly starts must not hang the test.
  const CommandResult refused = RunCommand(
      GALLOPD_PATH, {"--listen", "0.0.0.0:0", "--db", ":memory:"}, dir_.path(), "timeout 60");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("add --tls-cert and --tls-key, and --token-file or --tls-client-ca, "
                             "or --insecure"),
            std::string::npos)
      << refused.err;
  WriteDefaultTokens();
  const CommandResult plaintext_tokens = RunCommand(
      GALLOPD_PATH,
      {"--listen", "0.0.0.0:0", "--db", ":memory:", "--token-file", token_file().string()},
      dir_.path(), "timeout 60");
  EXPECT_EQ(plaintext_tokens.exit_code, 2);
  EXPECT_NE(plaintext_tokens.err.find("add --tls-cert and --tls-key, or --insecure"),
            std::string::npos)
      << plaintext_tokens.err;

  GallopdOptions options;
  options.listen = "0.0.0.0:0";
  options.args = {"--insecure"};
  Start(options);
  EXPECT_EQ(server_->address().rfind("127.0.0.1:", 0), 0u) << server_->address();
  EXPECT_THAT(ListAnimations(*server_->NewStub()), IsOk());
}

}  // namespace
}  // namespace gallop::testing
