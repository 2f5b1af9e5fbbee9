#include "core/io/gltf_animation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/io/gltf_accessor.h"
#include "core/io/tinygltf.h"
#include "core/status_macros.h"

namespace gallop {
namespace {

constexpr int64_t kMaxFrames = int64_t{1} << 20;

enum class Path { kTranslation, kRotation, kScale, kWeights };
enum class Interpolation { kStep, kLinear, kCubicSpline };

struct Channel {
  int node = -1;
  Path path = Path::kTranslation;
  int width = 0;  // values per keyframe: 3, 4 or the node's morph target count
  Interpolation interpolation = Interpolation::kLinear;
  std::vector<float> times;
  std::vector<float> values;
};

absl::Status Invalid(absl::string_view source, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(source, ": ", what));
}

absl::StatusOr<std::vector<Channel>> ReadChannels(const tinygltf::Model& model,
                                                  const GltfScene& scene, int a, int64_t max_values,
                                                  absl::string_view source) {
  const tinygltf::Animation& animation = model.animations[a];
  if (animation.channels.empty()) {
    return Invalid(source, absl::StrCat("animations[", a, "] has no channels"));
  }
  std::vector<Channel> channels;
  int64_t total_values = 0;
  for (size_t c = 0; c < animation.channels.size(); ++c) {
    const tinygltf::AnimationChannel& in = animation.channels[c];
    const std::string field = absl::StrCat("animations[", a, "].channels[", c, "]");
    Channel out;
    if (in.target_node < 0 || static_cast<size_t>(in.target_node) >= model.nodes.size()) {
      return Invalid(source, absl::StrCat(field, ".target.node ", in.target_node,
                                          " out of range (file has ", model.nodes.size(), ")"));
    }
    out.node = in.target_node;
    if (in.target_path == "translation") {
      out.path = Path::kTranslation;
      out.width = 3;
    } else if (in.target_path == "rotation") {
      out.path = Path::kRotation;
      out.width = 4;
    } else if (in.target_path == "scale") {
      out.path = Path::kScale;
      out.width = 3;
    } else if (in.target_path == "weights") {
      out.path = Path::kWeights;
      out.width = scene.morph_targets[out.node];
      if (out.width == 0) {
        return Invalid(source, absl::StrCat(field, ": animates the weights of nodes[", out.node,
                                            "], which has no morph targets"));
      }
    } else {
      return Invalid(source, absl::StrCat(field, ".target.path '", in.target_path, "' is unknown"));
    }
    if (out.path != Path::kWeights && !model.nodes[out.node].matrix.empty()) {
      return Invalid(source, absl::StrCat(field, ": nodes[", out.node,
                                          "] has a matrix, which a channel cannot animate"));
    }
    if (in.sampler < 0 || static_cast<size_t>(in.sampler) >= animation.samplers.size()) {
      return Invalid(source, absl::StrCat(field, ".sampler ", in.sampler, " out of range (",
                                          animation.samplers.size(), " samplers)"));
    }
    const tinygltf::AnimationSampler& sampler = animation.samplers[in.sampler];
    const std::string sampler_field =
        absl::StrCat("animations[", a, "].samplers[", in.sampler, "]");
    if (sampler.interpolation.empty() || sampler.interpolation == "LINEAR") {
      out.interpolation = Interpolation::kLinear;
    } else if (sampler.interpolation == "STEP") {
      out.interpolation = Interpolation::kStep;
    } else if (sampler.interpolation == "CUBICSPLINE") {
      out.interpolation = Interpolation::kCubicSpline;
    } else {
      return Invalid(source, absl::StrCat(sampler_field, ".interpolation '", sampler.interpolation,
                                          "' is unknown"));
    }
    GALLOP_ASSIGN_OR_RETURN(out.times, ReadFloatAccessor(model, sampler.input, 1, false,
                                                         {source, sampler_field + ".input"}));
    if (out.times.empty()) {
      return Invalid(source, absl::StrCat(sampler_field, ".input has no keyframes"));
    }
    for (size_t k = 1; k < out.times.size(); ++k) {
      if (out.times[k] < out.times[k - 1]) {
        return Invalid(source, absl::StrCat(sampler_field, ".input: keyframe ", k, " at ",
                                            out.times[k], " s comes before keyframe ", k - 1,
                                            " at ", out.times[k - 1], " s"));
      }
    }
    const bool normalized_ok = out.path == Path::kRotation || out.path == Path::kWeights;
    const int components = out.path == Path::kWeights ? 1 : out.width;
    GALLOP_ASSIGN_OR_RETURN(out.values,
                            ReadFloatAccessor(model, sampler.output, components, normalized_ok,
                                              {source, sampler_field + ".output"}));
    const int per_key = out.interpolation == Interpolation::kCubicSpline ? 3 : 1;
    const uint64_t want = static_cast<uint64_t>(out.times.size()) * out.width * per_key;
    if (out.values.size() != want) {
      return Invalid(
          source, absl::StrCat(sampler_field, ".output: ", out.values.size(), " values, expected ",
                               want, " (", out.times.size(), " keyframes x ", out.width,
                               per_key == 3 ? " x 3" : "", ")"));
    }
    // A sampler shared by many channels is read once per channel.
    total_values += static_cast<int64_t>(out.times.size() + out.values.size());
    if (total_values > max_values) {
      return absl::ResourceExhaustedError(absl::StrCat(
          source, ": ", field, ": the clip's keyframes exceed ", max_values, " values"));
    }
    channels.push_back(std::move(out));
  }
  return channels;
}

// Value c of keyframe k (its value, not a CUBICSPLINE tangent).
double KeyValue(const Channel& ch, size_t k, int c) {
  const size_t slot = ch.interpolation == Interpolation::kCubicSpline ? 3 * k + 1 : k;
  return ch.values[slot * ch.width + c];
}

Eigen::Quaterniond KeyRotation(const Channel& ch, size_t k) {
  return Eigen::Quaterniond(KeyValue(ch, k, 3), KeyValue(ch, k, 0), KeyValue(ch, k, 1),
                            KeyValue(ch, k, 2));
}

// Writes the channel's value at time t into out[0 .. width).
void Sample(const Channel& ch, double t, double* out) {
  const size_t last = ch.times.size() - 1;
  size_t k = 0;
  double s = 0;
  if (t >= ch.times[last]) {
    k = last;
  } else if (t > ch.times[0]) {
    k = static_cast<size_t>(std::upper_bound(ch.times.begin(), ch.times.end(), t) -
                            ch.times.begin()) -
        1;
    s = (t - ch.times[k]) / (static_cast<double>(ch.times[k + 1]) - ch.times[k]);
  }
  if (s == 0 || ch.interpolation == Interpolation::kStep) {
    for (int c = 0; c < ch.width; ++c) out[c] = KeyValue(ch, k, c);
    return;
  }
  if (ch.interpolation == Interpolation::kLinear) {
    if (ch.path == Path::kRotation) {
      const Eigen::Quaterniond q =
          KeyRotation(ch, k).normalized().slerp(s, KeyRotation(ch, k + 1).normalized());
      out[0] = q.x();
      out[1] = q.y();
      out[2] = q.z();
      out[3] = q.w();
      return;
    }
    for (int c = 0; c < ch.width; ++c) {
      out[c] = (1 - s) * KeyValue(ch, k, c) + s * KeyValue(ch, k + 1, c);
    }
    return;
  }
  // CUBICSPLINE: Hermite spline over [in-tangent, value, out-tangent] triples, tangents scaled by
  // the keyframe interval.
  const double td = static_cast<double>(ch.times[k + 1]) - ch.times[k];
  const double s2 = s * s;
  const double s3 = s2 * s;
  const auto at = [&](size_t key, int part, int c) -> double {
    return ch.values[(3 * key + part) * ch.width + c];
  };
  for (int c = 0; c < ch.width; ++c) {
    out[c] = (2 * s3 - 3 * s2 + 1) * at(k, 1, c) + (s3 - 2 * s2 + s) * td * at(k, 2, c) +
             (-2 * s3 + 3 * s2) * at(k + 1, 1, c) + (s3 - s2) * td * at(k + 1, 0, c);
  }
  if (ch.path == Path::kRotation) {
    const double norm =
        std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
    if (norm > 0) {
      for (int c = 0; c < 4; ++c) out[c] /= norm;
    }
  }
}

absl::StatusOr<std::vector<double>> SampleTimes(const std::vector<Channel>& channels,
                                                double sample_rate, int a,
                                                absl::string_view source) {
  if (!(sample_rate >= 0) || !std::isfinite(sample_rate)) {
    return Invalid(source, absl::StrCat("sample rate ", sample_rate,
                                        " frames per second, expected > 0 and finite, or 0"));
  }
  std::vector<double> times;
  for (const Channel& ch : channels) times.insert(times.end(), ch.times.begin(), ch.times.end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  if (sample_rate > 0) {
    const double first = times.front();
    const double span = (times.back() - first) * sample_rate;
    if (!(span < static_cast<double>(kMaxFrames))) {
      return absl::ResourceExhaustedError(absl::StrCat(
          source, ": animations[", a, "] spans ", times.back() - first, " s, more than ",
          kMaxFrames, " frames at ", sample_rate, " frames per second"));
    }
    // The small slack keeps the last keyframe when the span is a whole number of frames that
    // floating point put a hair below.
    const int64_t frames = static_cast<int64_t>(std::floor(span + 1e-9)) + 1;
    times.resize(frames);
    for (int64_t k = 0; k < frames; ++k) times[k] = first + static_cast<double>(k) / sample_rate;
  }
  if (static_cast<int64_t>(times.size()) > kMaxFrames) {
    return absl::ResourceExhaustedError(absl::StrCat(source, ": animations[", a, "] has ",
                                                     times.size(), " keyframe times, more than ",
                                                     kMaxFrames));
  }
  if (times.size() < 2) {
    return Invalid(source, absl::StrCat("animations[", a, "] samples to ", times.size(),
                                        " frame; an animation needs at least 2"));
  }
  return times;
}

// A node's pose at one time: its own TRS (or matrix) and morph weights, then the channels'.
struct Pose {
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();
  std::vector<double> weights;
};

std::vector<Pose> RestPoses(const tinygltf::Model& model, const GltfScene& scene) {
  std::vector<Pose> poses(model.nodes.size());
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    const tinygltf::Node& node = model.nodes[i];
    Pose& pose = poses[i];
    if (node.translation.size() == 3) {
      pose.translation =
          Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]);
    }
    if (node.rotation.size() == 4) {
      pose.rotation = Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1],
                                         node.rotation[2]);
    }
    if (node.scale.size() == 3)
      pose.scale = Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]);
    pose.weights = scene.default_weights[i];
  }
  return poses;
}

Eigen::Matrix4d LocalMatrix(const tinygltf::Node& node, const Pose& pose) {
  if (node.matrix.size() == 16) {
    Eigen::Matrix4d m;
    for (int k = 0; k < 16; ++k) m(k % 4, k / 4) = node.matrix[k];  // column-major
    return m;
  }
  const double norm = pose.rotation.norm();
  const Eigen::Quaterniond q =
      norm > 0 ? pose.rotation.normalized() : Eigen::Quaterniond::Identity();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = q.toRotationMatrix() * pose.scale.asDiagonal();
  m.topRightCorner<3, 1>() = pose.translation;
  return m;
}

}  // namespace

absl::StatusOr<GltfFrames> EvaluateGltfAnimation(const tinygltf::Model& model,
                                                 const GltfScene& scene, int animation,
                                                 double sample_rate, int64_t max_coordinates,
                                                 absl::string_view source) {
  if (animation < 0 || static_cast<size_t>(animation) >= model.animations.size()) {
    return Invalid(source, absl::StrCat("animation ", animation, " out of range (file has ",
                                        model.animations.size(), ")"));
  }
  GALLOP_ASSIGN_OR_RETURN(const std::vector<Channel> channels,
                          ReadChannels(model, scene, animation, max_coordinates, source));
  GltfFrames frames;
  GALLOP_ASSIGN_OR_RETURN(frames.times, SampleTimes(channels, sample_rate, animation, source));
  const int64_t per_frame = static_cast<int64_t>(scene.num_vertices) * 3;
  if (per_frame > 0 && static_cast<int64_t>(frames.times.size()) > max_coordinates / per_frame) {
    return absl::ResourceExhaustedError(
        absl::StrCat(source, ": ", frames.times.size(), " frames of ", scene.num_vertices,
                     " vertices exceed ", max_coordinates, " coordinates"));
  }
  frames.positions.resize(frames.times.size() * per_frame);

  const std::vector<Pose> rest = RestPoses(model, scene);
  std::vector<Pose> poses;
  std::vector<Eigen::Matrix4d> world(model.nodes.size(), Eigen::Matrix4d::Identity());
  std::map<int, std::vector<Eigen::Matrix4d>> joint_matrices;
  std::vector<double> value(4);
  for (size_t f = 0; f < frames.times.size(); ++f) {
    const double t = frames.times[f];
    poses = rest;
    for (const Channel& ch : channels) {
      Pose& pose = poses[ch.node];
      value.resize(ch.width);
      Sample(ch, t, value.data());
      switch (ch.path) {
        case Path::kTranslation:
          pose.translation = Eigen::Vector3d(value[0], value[1], value[2]);
          break;
        case Path::kRotation:
          pose.rotation = Eigen::Quaterniond(value[3], value[0], value[1], value[2]);
          break;
        case Path::kScale:
          pose.scale = Eigen::Vector3d(value[0], value[1], value[2]);
          break;
        case Path::kWeights:
          pose.weights = value;
          break;
      }
    }
    for (const int node : scene.order) {
      const Eigen::Matrix4d local = LocalMatrix(model.nodes[node], poses[node]);
      const int parent = scene.parent[node];
      world[node] = parent < 0 ? local : world[parent] * local;
    }
    for (const auto& [index, skin] : scene.skins) {
      std::vector<Eigen::Matrix4d>& m = joint_matrices[index];
      m.resize(skin.joints.size());
      for (size_t j = 0; j < skin.joints.size(); ++j)
        m[j] = world[skin.joints[j]] * skin.inverse_bind[j];
    }
    float* out = frames.positions.data() + f * per_frame;
    for (const GltfPrimitive& p : scene.primitives) {
      const std::vector<double>& weights = poses[p.node].weights;
      for (int v = 0; v < p.num_vertices; ++v) {
        Eigen::Vector4d x(p.positions[3 * v], p.positions[3 * v + 1], p.positions[3 * v + 2], 1);
        for (size_t k = 0; k < p.targets.size(); ++k) {
          if (p.targets[k].empty()) continue;
          for (int c = 0; c < 3; ++c) x[c] += weights[k] * p.targets[k][3 * v + c];
        }
        Eigen::Vector4d y;
        if (p.skin >= 0) {
          const std::vector<Eigen::Matrix4d>& m = joint_matrices[p.skin];
          Eigen::Matrix4d blend = Eigen::Matrix4d::Zero();
          for (size_t s = 0; s < p.joints.size(); ++s) {
            for (int c = 0; c < 4; ++c) {
              const float w = p.weights[s][4 * v + c];
              if (w != 0) blend += w * m[p.joints[s][4 * v + c]];
            }
          }
          y = blend * x;
        } else {
          y = world[p.node] * x;
        }
        float* xyz = out + 3 * static_cast<int64_t>(p.first_vertex + v);
        for (int c = 0; c < 3; ++c) xyz[c] = static_cast<float>(y[c]);
      }
    }
  }
  return frames;
}

}  // namespace gallop
