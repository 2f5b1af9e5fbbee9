// The options of a method (core/method.h): the analysis, the cluster model and the score, one
// struct so that the option table (core/option_table.h) reaches every option through it.
#ifndef GALLOP_CORE_METHOD_OPTIONS_H_
#define GALLOP_CORE_METHOD_OPTIONS_H_

#include <string>

#include "core/analysis_pipeline.h"
#include "core/similarity/motion_model.h"

namespace gallop {

struct MethodOptions {
  // "thesis", "graphs", "fused", "motion", or "custom" once a caller changed a field.
  std::string name = "thesis";
  // Strain, temporal and spatio-temporal segmentation (the evolving graph has no options).
  AnalysisOptions analysis;
  // Graph edit distance, prototypes, PCA, K-means and the Smith-Waterman scoring.
  MotionModelOptions model;
  // Extension, 0 = off (rho alone): the weight in [0, 1] of the strain-histogram affinity in
  // the score results are ranked by (MotionScore). > 0 needs analysis.compute_histograms.
  double histogram_weight = 0;

  bool operator==(const MethodOptions&) const = default;
};

}  // namespace gallop

#endif  // GALLOP_CORE_METHOD_OPTIONS_H_
