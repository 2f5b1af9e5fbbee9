#include "server/proto_convert.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "core/analysis/strain_histograms.h"
#include "core/method.h"
#include "core/status_util.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

v1::AnimationHeader GoodHeader() {
  v1::AnimationHeader h;
  h.set_name("horse");
  h.add_tags("gallop");
  h.add_tags("horse");
  h.add_tags("gallop");
  h.set_frame_rate(24);
  return h;
}

TEST(ProtoConvertTest, HeaderIsNormalisedAndDefaultsFilledIn) {
  v1::AnimationHeader h = GoodHeader();
  h.mutable_options()->set_tau_s(0.25);
  absl::StatusOr<UploadHeader> header = UploadHeaderFromProto(h, true);
  ASSERT_THAT(header, IsOk());
  EXPECT_EQ(header->name, "horse");
  EXPECT_THAT(header->tags, ElementsAre("gallop", "horse"));
  EXPECT_EQ(header->frame_rate, 24);
  // Lags and segment sizes in seconds are measured at the upload's own rate.
  EXPECT_EQ(header->options.frame_rate, 24);
  EXPECT_EQ(header->options.spatiotemporal.tau_s, 0.25);
  EXPECT_EQ(header->options.temporal.theta1, AnalysisOptions().temporal.theta1);
}

TEST(ProtoConvertTest, EveryInvalidHeaderFieldIsNamed) {
  const auto with = [](auto edit) {
    v1::AnimationHeader h = GoodHeader();
    edit(h);
    return h;
  };
  const struct {
    v1::AnimationHeader header;
    std::string field;
  } cases[] = {
      {with([](v1::AnimationHeader& h) { h.clear_name(); }), "header.name"},
      {with([](v1::AnimationHeader& h) { h.set_name(std::string(257, 'n')); }), "header.name"},
      {with([](v1::AnimationHeader& h) { h.add_tags(""); }), "header.tags[3]"},
      {with([](v1::AnimationHeader& h) { h.add_tags(std::string(65, 't')); }), "header.tags[3]"},
      {with([](v1::AnimationHeader& h) {
         for (int i = 0; i < 33; ++i) h.add_tags(absl::StrCat("t", i));
       }),
       "header.tags holds 35"},
      {with([](v1::AnimationHeader& h) { h.set_frame_rate(0); }), "header.frame_rate"},
      {with([](v1::AnimationHeader& h) { h.set_frame_rate(-1); }), "header.frame_rate"},
      {with([](v1::AnimationHeader& h) { h.set_frame_rate(1.0 / 0.0); }), "header.frame_rate"},
      {with([](v1::AnimationHeader& h) { h.mutable_options()->set_theta1(1.5); }),
       "header.options.theta1"},
      {with([](v1::AnimationHeader& h) { h.mutable_options()->set_theta2(-0.1); }),
       "header.options.theta2"},
      {with([](v1::AnimationHeader& h) { h.mutable_options()->set_tau_s(2); }),
       "header.options.tau_s"},
      {with([](v1::AnimationHeader& h) { h.mutable_options()->set_min_segment_voxels(-1); }),
       "header.options.min_segment_voxels"},
      {with([](v1::AnimationHeader& h) { h.mutable_options()->set_rest_frame(-2); }),
       "header.options.rest_frame"},
  };
  for (const auto& c : cases) {
    const absl::Status s = UploadHeaderFromProto(c.header, true).status();
    EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument)) << c.field;
    EXPECT_THAT(s.message(), HasSubstr(c.field));
  }
  v1::AnimationHeader nameless = GoodHeader();
  nameless.clear_name();
  EXPECT_THAT(UploadHeaderFromProto(nameless, /*require_name=*/false), IsOk());
}

TEST(ProtoConvertTest, RestFrameIsCheckedAgainstTheFrameCount) {
  AnalysisOptions options;
  options.strain.rest_frame = 10;
  const absl::Status s = ValidateAnalysisOptionsForFrames(options, 10);
  EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(s.message(), HasSubstr("[0, 10)"));
  options.strain.rest_frame = 9;
  EXPECT_THAT(ValidateAnalysisOptionsForFrames(options, 10), IsOk());
}

TEST(ProtoConvertTest, StoredOptionsJsonEchoesTheEffectiveOptions) {
  AnalysisOptions options;
  options.temporal.theta1 = 0.4;
  options.spatiotemporal.min_segment_voxels = 7;
  options.strain.rest_frame = 3;
  v1::AnalysisOptions echoed;
  ASSERT_THAT(
      AnalysisOptionsJsonToProto(AnalysisOptionsToJson(options, GraphsMethod()), 1, &echoed),
      IsOk());
  v1::AnalysisOptions expected;
  AnalysisOptionsToProto(options, &expected);
  EXPECT_EQ(echoed.SerializeAsString(), expected.SerializeAsString());
  EXPECT_THAT(AnalysisOptionsJsonToProto("[1]", 5, &echoed), StatusIs(absl::StatusCode::kDataLoss));
}

TEST(ProtoConvertTest, StoredOptionsNameTheHistogramRowFormatOnlyWhenThereAreHistograms) {
  // A server compares this text with the stored one to find analyses to redo: fused histograms
  // stored with a row for every frame lack the key and are redone; a method without histograms
  // does not get the key, so adding it redid no analysis of theirs.
  const MethodOptions fused = FusedMethod();
  const nlohmann::json with = nlohmann::json::parse(AnalysisOptionsToJson(fused.analysis, fused));
  EXPECT_EQ(with.at("histograms_version"), kStrainHistogramsVersion);
  const MethodOptions plain = GraphsMethod();
  const nlohmann::json without =
      nlohmann::json::parse(AnalysisOptionsToJson(plain.analysis, plain));
  EXPECT_FALSE(without.contains("histograms_version"));
  EXPECT_EQ(without.size(), 7u);  // theta1, theta2, tau_s, min_segment_voxels, rest_frame,
                                  // method, described
}

TEST(ProtoConvertTest, UpdateRequestsChangeOnlyTheMaskedFieldsWithinTheUploadLimits) {
  v1::UpdateAnimationRequest request;
  request.mutable_animation()->set_id(7);
  request.mutable_animation()->set_name("renamed");
  request.mutable_animation()->add_tags("walk");
  request.mutable_animation()->add_tags("horse");
  request.mutable_animation()->add_tags("walk");
  request.mutable_update_mask()->add_paths("tags");
  absl::StatusOr<UpdateAnimationCall> call = UpdateFromProto(request);
  ASSERT_THAT(call, IsOk());
  EXPECT_EQ(call->id, 7);
  EXPECT_FALSE(call->update.name.has_value());  // not in the mask: the name stays
  EXPECT_EQ(call->update.tags, (std::vector<std::string>{"horse", "walk"}));

  request.mutable_update_mask()->add_paths("name");
  call = UpdateFromProto(request);
  ASSERT_THAT(call, IsOk());
  EXPECT_EQ(call->update.name, "renamed");

  // "tags" with no tags clears them.
  request.mutable_animation()->clear_tags();
  call = UpdateFromProto(request);
  ASSERT_THAT(call, IsOk());
  EXPECT_EQ(call->update.tags, std::vector<std::string>{});
}

TEST(ProtoConvertTest, UpdateRequestsWithABadMaskIdNameOrTagsNameTheFieldAtFault) {
  const auto field_of = [](const v1::UpdateAnimationRequest& request) {
    const absl::Status status = UpdateFromProto(request).status();
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kInvalidArgument));
    return StatusFields(status);
  };
  v1::UpdateAnimationRequest good;
  good.mutable_animation()->set_id(3);
  good.mutable_animation()->set_name("ok");
  good.mutable_update_mask()->add_paths("name");

  v1::UpdateAnimationRequest empty_mask = good;
  empty_mask.clear_update_mask();
  EXPECT_THAT(field_of(empty_mask), ::testing::ElementsAre("update_mask"));
  v1::UpdateAnimationRequest unknown = good;
  unknown.mutable_update_mask()->add_paths("frame_rate");
  EXPECT_THAT(field_of(unknown), ::testing::ElementsAre("update_mask.paths[1]"));
  v1::UpdateAnimationRequest no_id = good;
  no_id.mutable_animation()->set_id(0);
  EXPECT_THAT(field_of(no_id), ::testing::ElementsAre("animation.id"));
  v1::UpdateAnimationRequest blank = good;
  blank.mutable_animation()->set_name(" ");
  EXPECT_THAT(field_of(blank), ::testing::ElementsAre("animation.name"));
  v1::UpdateAnimationRequest many = good;
  many.mutable_update_mask()->set_paths(0, "tags");
  for (int i = 0; i < 33; ++i) many.mutable_animation()->add_tags(absl::StrCat("t", i));
  EXPECT_THAT(field_of(many), ::testing::ElementsAre("animation.tags"));
  v1::UpdateAnimationRequest long_tag = good;
  long_tag.mutable_update_mask()->set_paths(0, "tags");
  long_tag.mutable_animation()->add_tags(std::string(65, 'x'));
  EXPECT_THAT(field_of(long_tag), ::testing::ElementsAre("animation.tags"));
}

TEST(ProtoConvertTest, TrainParamsTakeTheServerMethodsValuesWhereUnsetAndCheckRanges) {
  TrainParams method;
  method.num_clusters = 48;
  method.pca_variance = 0.9;
  method.max_prototypes = 200;
  method.seed = 7;
  absl::StatusOr<TrainParams> unset = TrainParamsFromProto(v1::TrainModelRequest(), method);
  ASSERT_THAT(unset, IsOk());
  EXPECT_EQ(unset->num_clusters, 48);
  EXPECT_EQ(unset->pca_variance, 0.9);
  EXPECT_EQ(unset->max_prototypes, 200);
  EXPECT_EQ(unset->seed, 7u);
  v1::TrainModelRequest set;
  set.set_num_clusters(5);
  set.set_pca_variance(0.5);
  set.set_max_prototypes(30);
  set.set_seed(9);
  absl::StatusOr<TrainParams> given = TrainParamsFromProto(set, method);
  ASSERT_THAT(given, IsOk());
  EXPECT_EQ(given->num_clusters, 5);
  EXPECT_EQ(given->pca_variance, 0.5);
  EXPECT_EQ(given->max_prototypes, 30);
  EXPECT_EQ(given->seed, 9u);
  v1::TrainModelRequest r;
  r.set_num_clusters(1);
  EXPECT_THAT(TrainParamsFromProto(r, method).status().message(), HasSubstr("num_clusters"));
  r.set_num_clusters(65);
  EXPECT_THAT(TrainParamsFromProto(r, method).status().message(), HasSubstr("num_clusters"));
  r.set_num_clusters(4);
  r.set_pca_variance(0);
  EXPECT_THAT(TrainParamsFromProto(r, method).status().message(), HasSubstr("pca_variance"));
  r.set_pca_variance(1);
  r.set_max_prototypes(5000);
  EXPECT_THAT(TrainParamsFromProto(r, method).status().message(), HasSubstr("max_prototypes"));
}

TEST(ProtoConvertTest, MatchesCarryTheKeyFrameRanges) {
  const std::vector<FrameRange> a = {{0, 4}, {5, 9}};
  const std::vector<FrameRange> b = {{0, 1}, {2, 2}, {3, 7}};
  google::protobuf::RepeatedPtrField<v1::MatchedRange> out;
  MatchesToProto({{0, 1}, {1, 2}}, a, b, &out);
  ASSERT_EQ(out.size(), 2);
  EXPECT_EQ(out[0].query().first(), 0);
  EXPECT_EQ(out[0].query().last(), 4);
  EXPECT_EQ(out[0].target().first(), 2);
  EXPECT_EQ(out[0].target().last(), 2);
  EXPECT_EQ(out[1].query_key_frame(), 1);
  EXPECT_EQ(out[1].target_key_frame(), 2);
  EXPECT_EQ(out[1].target().last(), 7);
}

TEST(ProtoConvertTest, TimestampsBeforeTheEpochKeepPositiveNanos) {
  google::protobuf::Timestamp t;
  TimeToProto(absl::FromUnixMicros(-1500000), &t);
  EXPECT_EQ(t.seconds(), -2);
  EXPECT_EQ(t.nanos(), 500000000);
}

}  // namespace
}  // namespace gallop::server
