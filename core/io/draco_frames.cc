// Per-frame Draco mesh coding of a deforming mesh (Draco: github.com/google/draco). Encoding builds
// the draco::Mesh directly (Draco's own OBJ reader would merge coincident vertices) and encodes the
// frames in parallel; decoding checks that every frame decodes to frame 0's face list, so one
// point-to-vertex map (from frame 0's vertex-index attribute) holds for all frames.
// Cost: Draco's O(V + N) per frame each way, plus an O(N) face comparison per decoded frame.
#include "core/io/draco_frames.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/io/draco_header.h"
#include "core/io/file_util.h"
#include "core/status_macros.h"
#include "core/status_util.h"
#include "draco/attributes/point_attribute.h"
#include "draco/compression/config/compression_shared.h"
#include "draco/compression/decode.h"
#include "draco/compression/encode.h"
#include "draco/core/decoder_buffer.h"
#include "draco/core/encoder_buffer.h"
#include "draco/mesh/mesh.h"
#include "draco/metadata/geometry_metadata.h"

namespace gallop {
namespace {

// Attribute metadata entry that marks the vertex-index attribute, and the mesh metadata entry
// that records how many vertices the encoded mesh had (edgebreaker may split or drop points).
constexpr char kNameEntry[] = "name";
constexpr char kVertexIdName[] = "gallop_vertex_id";
constexpr char kNumVerticesEntry[] = "gallop_num_vertices";

// The draco::Mesh of one frame; positions and vertex ids are overwritten per frame, faces and
// attribute layout stay fixed.
struct FrameMesh {
  draco::Mesh mesh;
  draco::PointAttribute* position = nullptr;
  draco::PointAttribute* vertex_id = nullptr;
};

std::unique_ptr<FrameMesh> MakeFrameMesh(const DeformingMesh& mesh) {
  auto frame = std::make_unique<FrameMesh>();
  const int num_vertices = mesh.num_vertices();
  draco::Mesh& m = frame->mesh;
  m.set_num_points(static_cast<draco::PointIndex::ValueType>(num_vertices));
  m.SetNumFaces(static_cast<size_t>(mesh.num_triangles()));
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    draco::Mesh::Face face;
    for (int k = 0; k < 3; ++k) face[k] = draco::PointIndex(mesh.triangles()(t, k));
    m.SetFace(draco::FaceIndex(t), face);
  }
  auto position = std::make_unique<draco::PointAttribute>();
  position->Init(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32, false, num_vertices);
  auto vertex_id = std::make_unique<draco::PointAttribute>();
  vertex_id->Init(draco::GeometryAttribute::GENERIC, 1, draco::DT_INT32, false, num_vertices);
  const int position_id = m.AddAttribute(std::move(position));
  const int vertex_id_id = m.AddAttribute(std::move(vertex_id));
  frame->position = m.attribute(position_id);
  frame->vertex_id = m.attribute(vertex_id_id);
  auto id_metadata = std::make_unique<draco::AttributeMetadata>();
  id_metadata->AddEntryString(kNameEntry, kVertexIdName);
  m.AddAttributeMetadata(vertex_id_id, std::move(id_metadata));
  m.metadata()->AddEntryInt(kNumVerticesEntry, num_vertices);
  return frame;
}

void SetFrame(const DeformingMesh& mesh, int p, FrameMesh* frame) {
  const float* xyz = mesh.frame(p).data();
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    frame->position->SetAttributeValue(draco::AttributeValueIndex(v), xyz + 3 * v);
    // Only frame 0's ids are read back; later frames keep the attribute (same layout, same
    // decoded order) with zeros, which compress to a few bytes.
    const int32_t id = p == 0 ? v : 0;
    frame->vertex_id->SetAttributeValue(draco::AttributeValueIndex(v), &id);
  }
}

absl::Status ValidateOptions(const DracoEncodeOptions& options) {
  if (options.position_quantization_bits < 0 || options.position_quantization_bits > 30) {
    return absl::InvalidArgumentError(absl::StrCat("Draco options: position_quantization_bits is ",
                                                   options.position_quantization_bits,
                                                   ", expected 0 (lossless) or 1..30"));
  }
  if (options.compression_level < 0 || options.compression_level > 10) {
    return absl::InvalidArgumentError(absl::StrCat("Draco options: compression_level is ",
                                                   options.compression_level, ", expected 0..10"));
  }
  return absl::OkStatus();
}

// Where messages about frame p point: the frame's file when decoding files, else the source.
class FrameNames {
 public:
  FrameNames(std::string source, absl::Span<const std::filesystem::path> files)
      : source_(source.empty() ? std::string("Draco frames") : std::move(source)), files_(files) {}
  std::string Prefix(int p) const {
    if (!files_.empty()) return absl::StrCat(files_[p].string(), ": frame ", p);
    return absl::StrCat(source_, ": frame ", p);
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
  absl::Span<const std::filesystem::path> files_;
};

// Integer and floating-point attribute types. Draco's value conversion reads a DT_BOOL value
// as a C++ bool, which is undefined for bytes other than 0 and 1, so such attributes (which no
// mesh writer produces for positions or ids) are refused before any value is read.
bool IsNumber(draco::DataType type) { return type >= draco::DT_INT8 && type <= draco::DT_FLOAT64; }

absl::StatusOr<std::unique_ptr<draco::Mesh>> DecodeOne(std::string_view bytes, int p,
                                                       const FrameNames& names) {
  if (const absl::Status declared = CheckDracoDeclaredCounts(bytes); !declared.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(names.Prefix(p), ": ", declared.message()));
  }
  draco::DecoderBuffer buffer;
  buffer.Init(bytes.data(), bytes.size());
  draco::Decoder decoder;
  auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
  if (!decoded.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(names.Prefix(p), ": not a Draco mesh (",
                                                   decoded.status().error_msg_string(), ")"));
  }
  std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
  if (mesh == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(names.Prefix(p), ": not a Draco mesh"));
  }
  const draco::PointAttribute* position =
      mesh->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  if (position == nullptr || position->num_components() != 3) {
    return absl::InvalidArgumentError(
        absl::StrCat(names.Prefix(p), ": has no 3-component position attribute"));
  }
  if (!IsNumber(position->data_type())) {
    return absl::InvalidArgumentError(
        absl::StrCat(names.Prefix(p), ": position attribute of data type ", position->data_type(),
                     ", expected an integer or floating-point type"));
  }
  return mesh;
}

// Frame 0 fixes the point -> vertex map and the triangles.
struct Layout {
  int num_points = 0;
  int num_vertices = 0;
  std::vector<int32_t> vertex_of_point;
  const draco::Mesh* frame0 = nullptr;
};

absl::StatusOr<Layout> LayoutOf(const draco::Mesh& frame0, const FrameNames& names) {
  Layout layout;
  layout.frame0 = &frame0;
  if (frame0.num_points() > static_cast<uint32_t>(std::numeric_limits<int32_t>::max())) {
    return absl::InvalidArgumentError(
        absl::StrCat(names.Prefix(0), ": ", frame0.num_points(), " points, more than int32"));
  }
  layout.num_points = static_cast<int>(frame0.num_points());
  layout.vertex_of_point.resize(layout.num_points);
  const int id_attribute = frame0.GetAttributeIdByMetadataEntry(kNameEntry, kVertexIdName);
  if (id_attribute < 0) {
    // Not written by EncodeDracoFrames(): keep Draco's point order.
    for (int i = 0; i < layout.num_points; ++i) layout.vertex_of_point[i] = i;
    layout.num_vertices = layout.num_points;
    return layout;
  }
  const draco::PointAttribute* ids = frame0.attribute(id_attribute);
  if (ids->num_components() != 1 || !IsNumber(ids->data_type())) {
    return absl::InvalidArgumentError(absl::StrCat(
        names.Prefix(0), ": vertex-index attribute has ", ids->num_components(),
        " components of type ", ids->data_type(), ", expected 1 integer or floating-point one"));
  }
  int32_t num_vertices = -1;
  if (frame0.GetMetadata() == nullptr ||
      !frame0.GetMetadata()->GetEntryInt(kNumVerticesEntry, &num_vertices) || num_vertices < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(names.Prefix(0), ": vertex-index attribute without a vertex count"));
  }
  // Every vertex is some point's, so a count above the points is a lie; checking it first keeps
  // the allocation below bounded by what was decoded rather than by a number the input wrote.
  if (num_vertices > layout.num_points) {
    return absl::InvalidArgumentError(
        absl::StrCat(names.Prefix(0), ": vertex count ", num_vertices, " (metadata ",
                     kNumVerticesEntry, ") exceeds the ", layout.num_points, " decoded points"));
  }
  layout.num_vertices = num_vertices;
  std::vector<char> seen(static_cast<size_t>(num_vertices), 0);
  for (int i = 0; i < layout.num_points; ++i) {
    int32_t id = -1;
    const draco::AttributeValueIndex value = ids->mapped_index(draco::PointIndex(i));
    if (value.value() >= ids->size() || !ids->ConvertValue<int32_t>(value, 1, &id) || id < 0 ||
        id >= num_vertices) {
      return absl::InvalidArgumentError(absl::StrCat(names.Prefix(0), ": point ", i,
                                                     " has vertex index ", id, ", outside [0, ",
                                                     num_vertices, ")"));
    }
    layout.vertex_of_point[i] = id;
    seen[id] = 1;
  }
  const auto missing = std::find(seen.begin(), seen.end(), 0);
  if (missing != seen.end()) {
    return absl::InvalidArgumentError(absl::StrCat(names.Prefix(0), ": vertex ",
                                                   missing - seen.begin(), " of ", num_vertices,
                                                   " is missing from the decoded points (Draco's "
                                                   "edgebreaker drops vertices no triangle uses)"));
  }
  return layout;
}

// Checks frame p against frame 0 and writes its positions, in vertex order, to `out` (V x 3).
absl::Status ExtractFrame(const draco::Mesh& frame, int p, const Layout& layout,
                          const FrameNames& names, float* out) {
  const draco::Mesh& frame0 = *layout.frame0;
  if (frame.num_faces() != frame0.num_faces()) {
    return absl::InvalidArgumentError(absl::StrCat(names.Prefix(p), " has ", frame.num_faces(),
                                                   " faces, expected ", frame0.num_faces()));
  }
  if (static_cast<int>(frame.num_points()) != layout.num_points) {
    return absl::InvalidArgumentError(absl::StrCat(names.Prefix(p), " has ", frame.num_points(),
                                                   " points, expected ", layout.num_points));
  }
  if (&frame != &frame0) {
    for (draco::FaceIndex f(0); f < frame.num_faces(); ++f) {
      if (frame.face(f) != frame0.face(f)) {
        return absl::InvalidArgumentError(absl::StrCat(
            names.Prefix(p), ": connectivity differs from frame 0 at face ", f.value()));
      }
    }
  }
  const draco::PointAttribute* position =
      frame.GetNamedAttribute(draco::GeometryAttribute::POSITION);
  const bool plain_float = position->data_type() == draco::DT_FLOAT32;
  for (int i = 0; i < layout.num_points; ++i) {
    const draco::AttributeValueIndex value = position->mapped_index(draco::PointIndex(i));
    float* xyz = out + static_cast<size_t>(layout.vertex_of_point[i]) * 3;
    if (value.value() >= position->size()) {
      return absl::InvalidArgumentError(
          absl::StrCat(names.Prefix(p), ": point ", i, " maps to no position"));
    }
    if (plain_float) {
      std::memcpy(xyz, position->GetAddress(value), 3 * sizeof(float));
    } else if (!position->ConvertValue<float>(value, 3, xyz)) {
      return absl::InvalidArgumentError(
          absl::StrCat(names.Prefix(p), ": position of point ", i, " is not convertible to float"));
    }
  }
  return absl::OkStatus();
}

// Frame 0's faces in vertex numbering.
absl::StatusOr<TriangleMatrix> TrianglesOf(const Layout& layout, const FrameNames& names) {
  const draco::Mesh& frame0 = *layout.frame0;
  TriangleMatrix triangles(static_cast<Eigen::Index>(frame0.num_faces()), 3);
  for (draco::FaceIndex f(0); f < frame0.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t point = frame0.face(f)[k].value();
      if (point >= static_cast<uint32_t>(layout.num_points)) {
        return absl::InvalidArgumentError(absl::StrCat(names.Prefix(0), ": face ", f.value(),
                                                       " refers to point ", point, " of ",
                                                       layout.num_points));
      }
      triangles(f.value(), k) = layout.vertex_of_point[point];
    }
  }
  return triangles;
}

absl::StatusOr<DeformingMesh> DecodeFrames(absl::Span<const std::string> frames,
                                           const FrameNames& names) {
  if (frames.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(names.source(), ": no frames"));
  }
  GALLOP_ASSIGN_OR_RETURN(const std::unique_ptr<draco::Mesh> frame0,
                          DecodeOne(frames[0], 0, names));
  GALLOP_ASSIGN_OR_RETURN(const Layout layout, LayoutOf(*frame0, names));
  const int num_frames = static_cast<int>(frames.size());
  const size_t frame_floats = static_cast<size_t>(layout.num_vertices) * 3;
  std::vector<float> positions(frame_floats * frames.size());
  std::vector<absl::Status> statuses(frames.size());
  statuses[0] = ExtractFrame(*frame0, 0, layout, names, positions.data());
#pragma omp parallel for schedule(dynamic, 1)
  for (int p = 1; p < num_frames; ++p) {
    auto decoded = DecodeOne(frames[p], p, names);
    statuses[p] = decoded.ok() ? ExtractFrame(**decoded, p, layout, names,
                                              positions.data() + p * frame_floats)
                               : decoded.status();
  }
  for (const absl::Status& status : statuses) GALLOP_RETURN_IF_ERROR(status);

  GALLOP_ASSIGN_OR_RETURN(TriangleMatrix triangles, TrianglesOf(layout, names));
  return DeformingMesh::Create(std::move(triangles), layout.num_vertices, std::move(positions),
                               names.source());
}

}  // namespace

absl::StatusOr<std::vector<std::string>> EncodeDracoFrames(const DeformingMesh& mesh,
                                                           const DracoEncodeOptions& options) {
  GALLOP_RETURN_IF_ERROR(ValidateOptions(options));
  const std::string where = mesh.source().empty() ? std::string("mesh") : mesh.source();
  // Draco's decoder refuses a mesh with more points than corners (measured with 1.5.5), so such
  // a mesh (many unused vertices) is rejected here rather than written undecodable.
  if (static_cast<int64_t>(mesh.num_vertices()) > 3 * static_cast<int64_t>(mesh.num_triangles())) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": ", mesh.num_vertices(), " vertices for ", mesh.num_triangles(),
                     " triangles; Draco cannot decode more vertices than triangle corners"));
  }
  if (options.method == DracoMethod::kEdgebreaker) {
    std::vector<char> used(static_cast<size_t>(mesh.num_vertices()), 0);
    const int32_t* corner = mesh.triangles().data();
    for (Eigen::Index c = 0; c < mesh.triangles().size(); ++c) used[corner[c]] = 1;
    const auto unused = std::find(used.begin(), used.end(), 0);
    if (unused != used.end()) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": vertex ", unused - used.begin(),
          " is used by no triangle; Draco's edgebreaker would drop it, so remove unused vertices "
          "or encode with DracoMethod::kSequential"));
    }
  }
  const int num_frames = mesh.num_frames();
  const int speed = 10 - options.compression_level;
  std::vector<std::string> frames(static_cast<size_t>(num_frames));
  std::vector<absl::Status> statuses(static_cast<size_t>(num_frames));
#pragma omp parallel
  {
    // One draco::Mesh per thread, reused across its frames: only the attribute values change.
    const std::unique_ptr<FrameMesh> frame = MakeFrameMesh(mesh);
    draco::Encoder encoder;
    encoder.SetSpeedOptions(speed, speed);
    encoder.SetEncodingMethod(options.method == DracoMethod::kEdgebreaker
                                  ? draco::MESH_EDGEBREAKER_ENCODING
                                  : draco::MESH_SEQUENTIAL_ENCODING);
    if (options.position_quantization_bits > 0) {
      encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION,
                                       options.position_quantization_bits);
    }
#pragma omp for schedule(dynamic, 1)
    for (int p = 0; p < num_frames; ++p) {
      SetFrame(mesh, p, frame.get());
      draco::EncoderBuffer buffer;
      const draco::Status status = encoder.EncodeMeshToBuffer(frame->mesh, &buffer);
      if (!status.ok()) {
        statuses[p] = absl::InternalError(absl::StrCat(
            where, ": frame ", p, ": Draco cannot encode: ", status.error_msg_string()));
      } else {
        frames[p].assign(buffer.data(), buffer.size());
      }
    }
  }
  for (const absl::Status& status : statuses) GALLOP_RETURN_IF_ERROR(status);
  return frames;
}

struct DracoFrameDecoder::State {
  std::unique_ptr<draco::Mesh> frame0;
  Layout layout;
  std::vector<float> positions;
};

DracoFrameDecoder::DracoFrameDecoder(std::string source, int max_vertices,
                                     std::string max_vertices_flag, int64_t max_triangles,
                                     std::string max_triangles_flag)
    : source_(std::move(source)),
      max_vertices_(max_vertices),
      max_vertices_flag_(std::move(max_vertices_flag)),
      max_triangles_(max_triangles),
      max_triangles_flag_(std::move(max_triangles_flag)) {}

absl::Status DracoFrameDecoder::CheckDeclaredCounts(std::string_view bytes, int p) const {
  const absl::StatusOr<DracoDeclaredCounts> counts = ReadDracoDeclaredCounts(bytes);
  if (!counts.ok()) return absl::OkStatus();  // DecodeOne refuses the frame, naming why
  const std::string prefix = FrameNames(source_, {}).Prefix(p);
  if (counts->points > static_cast<uint64_t>(std::max(0, max_vertices_))) {
    return WithLimit(absl::ResourceExhaustedError(absl::StrCat(
                         prefix, " declares ", counts->points, " points, over the limit of ",
                         max_vertices_, " vertices (", max_vertices_flag_, ")")),
                     max_vertices_flag_, max_vertices_);
  }
  if (counts->faces > static_cast<uint64_t>(std::max<int64_t>(0, max_triangles_))) {
    return WithLimit(absl::ResourceExhaustedError(absl::StrCat(
                         prefix, " declares ", counts->faces, " triangles, over the limit of ",
                         max_triangles_, " (", max_triangles_flag_, ")")),
                     max_triangles_flag_, max_triangles_);
  }
  return absl::OkStatus();
}
DracoFrameDecoder::~DracoFrameDecoder() = default;
DracoFrameDecoder::DracoFrameDecoder(DracoFrameDecoder&&) noexcept = default;
DracoFrameDecoder& DracoFrameDecoder::operator=(DracoFrameDecoder&&) noexcept = default;

int DracoFrameDecoder::num_vertices() const {
  return state_ == nullptr ? 0 : state_->layout.num_vertices;
}

int DracoFrameDecoder::num_triangles() const {
  return state_ == nullptr ? 0 : static_cast<int>(state_->frame0->num_faces());
}

int64_t DracoFrameDecoder::bytes_per_frame() const {
  return int64_t{3} * static_cast<int64_t>(sizeof(float)) * num_vertices();
}

absl::Status DracoFrameDecoder::Add(std::string_view bytes) {
  if (failed_) {
    return absl::FailedPreconditionError(
        absl::StrCat(source_, ": frame ", frames_, " follows a frame that failed to decode"));
  }
  failed_ = true;  // until this frame is in
  const FrameNames names(source_, {});
  const int p = frames_;
  GALLOP_RETURN_IF_ERROR(CheckDeclaredCounts(bytes, p));
  GALLOP_ASSIGN_OR_RETURN(std::unique_ptr<draco::Mesh> mesh, DecodeOne(bytes, p, names));
  if (p == 0) {
    auto state = std::make_unique<State>();
    state->frame0 = std::move(mesh);
    GALLOP_ASSIGN_OR_RETURN(state->layout, LayoutOf(*state->frame0, names));
    state->layout.frame0 = state->frame0.get();  // LayoutOf saw the same mesh
    if (state->layout.num_vertices > max_vertices_) {
      return WithLimit(
          absl::ResourceExhaustedError(absl::StrCat(
              names.Prefix(0), " has ", state->layout.num_vertices, " vertices, over the limit of ",
              max_vertices_, " (", max_vertices_flag_, ")")),
          max_vertices_flag_, max_vertices_);
    }
    state_ = std::move(state);
  }
  std::vector<float>& positions = state_->positions;
  const size_t frame_floats = static_cast<size_t>(state_->layout.num_vertices) * 3;
  positions.resize(positions.size() + frame_floats);
  const draco::Mesh& frame = p == 0 ? *state_->frame0 : *mesh;
  const absl::Status extracted =
      ExtractFrame(frame, p, state_->layout, names, positions.data() + p * frame_floats);
  if (!extracted.ok()) {
    positions.resize(positions.size() - frame_floats);
    return extracted;
  }
  ++frames_;
  failed_ = false;
  return absl::OkStatus();
}

absl::StatusOr<DeformingMesh> DracoFrameDecoder::Finish() {
  const FrameNames names(source_, {});
  if (state_ == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(names.source(), ": no frames"));
  }
  const std::unique_ptr<State> state = std::move(state_);
  frames_ = 0;
  GALLOP_ASSIGN_OR_RETURN(TriangleMatrix triangles, TrianglesOf(state->layout, names));
  return DeformingMesh::Create(std::move(triangles), state->layout.num_vertices,
                               std::move(state->positions), names.source());
}

absl::StatusOr<DeformingMesh> DecodeDracoFrames(absl::Span<const std::string> frames,
                                                std::string source) {
  return DecodeFrames(frames, FrameNames(std::move(source), {}));
}

absl::StatusOr<DeformingMesh> ReadDracoFrames(absl::Span<const std::filesystem::path> files) {
  std::vector<std::string> frames(files.size());
  for (size_t p = 0; p < files.size(); ++p) {
    GALLOP_ASSIGN_OR_RETURN(frames[p], ReadFileToString(files[p]));
  }
  std::string source = files.empty() ? std::string() : files.front().parent_path().string();
  return DecodeFrames(frames, FrameNames(std::move(source), files));
}

absl::StatusOr<DeformingMesh> ReadDracoFolder(const std::filesystem::path& dir) {
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::filesystem::path> files,
                          ListFramesByNumber(dir, ".drc"));
  std::vector<std::string> frames(files.size());
  for (size_t p = 0; p < files.size(); ++p) {
    GALLOP_ASSIGN_OR_RETURN(frames[p], ReadFileToString(files[p]));
  }
  return DecodeFrames(frames, FrameNames(dir.string(), files));
}

absl::Status WriteDracoFolder(const DeformingMesh& mesh, const std::filesystem::path& dir,
                              const DracoEncodeOptions& options) {
  GALLOP_ASSIGN_OR_RETURN(const std::vector<std::string> frames, EncodeDracoFrames(mesh, options));
  GALLOP_RETURN_IF_ERROR(PrepareEmptyFrameFolder(dir, ".drc"));
  for (size_t p = 0; p < frames.size(); ++p) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%04zu.drc", p);
    GALLOP_RETURN_IF_ERROR(WriteStringToFile(dir / name, frames[p]));
  }
  return absl::OkStatus();
}

}  // namespace gallop
