// How alike do two animations move? What `gallop compare A B` computes, in a few calls.
// Usage: compare A B, each an OBJ + PC2, a folder of per-frame OBJ or Draco files (see
// docs/formats.md). Prints rho, the fused score and the matched frame ranges.
#include <iostream>

#include "core/analysis/strain_histograms.h"
#include "core/io/read_any.h"
#include "core/method.h"

using namespace gallop;

int main(int argc, char** argv) {
  if (argc != 3) return 2;
  const MethodOptions method = DefaultMethod();  // the "fused" preset
  Analysis analysis[2];
  for (int i = 0; i < 2; ++i) {
    absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(argv[i + 1]);  // OBJ+PC2, OBJ, Draco
    if (!mesh.ok()) return std::cerr << mesh.status() << "\n", 1;
    if (absl::Status s = ValidateAnalysisOptions(method.analysis, mesh->num_frames()); !s.ok()) {
      return std::cerr << s << "\n", 1;
    }
    analysis[i] = AnalyzeMesh(*mesh, method.analysis);  // strain ... evolving graph, histograms
  }
  // Pairwise mode: a cluster model fitted on the key-frame graphs of the two animations alone.
  absl::StatusOr<PairwiseLabels> labels =
      LabelPair(KeyFrameGraphs(analysis[0].graph), KeyFrameGraphs(analysis[1].graph), method.model);
  if (!labels.ok()) return std::cerr << labels.status() << "\n", 1;
  const Similarity s = ComputeSimilarity(labels->a, labels->b, labels->scoring);
  const double affinity = HistogramAffinity(analysis[0].histograms, analysis[1].histograms);
  std::cout << "rho " << s.rho << ", score " << MotionScore(method, s.rho, affinity) << "\n";
  for (const auto& [a, b] :
       MatchedFrameRanges(KeyFrameRanges(analysis[0].graph), KeyFrameRanges(analysis[1].graph),
                          s.alignment.pairs)) {
    std::cout << "frames " << a.first << "-" << a.last << " ~ " << b.first << "-" << b.last << "\n";
  }
}
