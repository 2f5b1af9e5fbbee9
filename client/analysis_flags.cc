#include "client/analysis_flags.h"

#include <CLI/CLI.hpp>
#include <map>
#include <string>

#include "client/analysis_report.h"

namespace gallop::client {

void AnalysisFlagSet::ApplyGiven(const AnalysisOptions& parsed, AnalysisOptions* target) const {
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) b.copy(parsed, target);
  }
}

bool AnalysisFlagSet::AnyGiven() const {
  for (const Binding& b : bindings_) {
    if (b.option->count() > 0) return true;
  }
  return false;
}

AnalysisFlagSet AddAnalysisFlags(CLI::App* cmd, AnalysisOptions& o) {
  AnalysisFlagSet set;
  auto bind = [&set](CLI::Option* option, void (*copy)(const AnalysisOptions&, AnalysisOptions*)) {
    set.bindings_.push_back({option, copy});
  };
  bind(
      cmd->add_option("--theta1", o.temporal.theta1, "Temporal threshold rho = theta1 * max Ds")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str(),
      [](const AnalysisOptions& f, AnalysisOptions* t) { t->temporal.theta1 = f.temporal.theta1; });
  bind(
      cmd->add_option("--theta2", o.temporal.theta2,
                      "Temporal segments shorter than theta2 * frames are merged")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str(),
      [](const AnalysisOptions& f, AnalysisOptions* t) { t->temporal.theta2 = f.temporal.theta2; });
  bind(cmd->add_option("--tau-s", o.spatiotemporal.tau_s,
                       "A voxel is deformed when its normalized previous-pose strain >= tau_s")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.tau_s = f.spatiotemporal.tau_s;
       });
  bind(cmd->add_option("--min-segment-voxels", o.spatiotemporal.min_segment_voxels,
                       "Drop deformed components with fewer voxels than this (0 keeps all)")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.min_segment_voxels = f.spatiotemporal.min_segment_voxels;
       });
  bind(cmd->add_option(
              "--fill-holes-fraction", o.spatiotemporal.fill_holes_fraction,
              "Extension (0 = the thesis): add enclosed rigid pieces up to this fraction of the "
              "triangles to each deformed footprint")
           ->check(CLI::Range(0.0, 0.999999))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.fill_holes_fraction = f.spatiotemporal.fill_holes_fraction;
       });
  bind(cmd->add_option(
              "--min-segment-fraction", o.spatiotemporal.min_segment_fraction,
              "Extension (0 = the thesis): also drop components with fewer voxels than this "
              "fraction of frames x triangles")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.min_segment_fraction = f.spatiotemporal.min_segment_fraction;
       });
  bind(cmd->add_option(
              "--min-segment-seconds", o.min_segment_seconds,
              "Extension (0 = the thesis): also drop components smaller than this share of the "
              "triangles times seconds (reads --frame-rate)")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->min_segment_seconds = f.min_segment_seconds;
       });
  bind(cmd->add_option(
              "--previous-lag-seconds", o.previous_lag_seconds,
              "Extension (0 = the thesis): previous-pose strains against the pose this many "
              "seconds back (reads --frame-rate)")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->previous_lag_seconds = f.previous_lag_seconds;
       });
  bind(cmd->add_option(
              "--hysteresis-ratio", o.spatiotemporal.hysteresis_ratio,
              "Extension (1 = the thesis): voxels >= ratio * tau_s join components that reach "
              "tau_s")
           ->check(CLI::Range(1e-9, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.hysteresis_ratio = f.spatiotemporal.hysteresis_ratio;
       });
  bind(cmd->add_flag("--temporal-first,!--no-temporal-first",
                     o.spatiotemporal.split_at_temporal_boundaries,
                     "Extension (off = the thesis): no spatio-temporal segment crosses a temporal "
                     "segment boundary"),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->spatiotemporal.split_at_temporal_boundaries =
             f.spatiotemporal.split_at_temporal_boundaries;
       });
  bind(cmd->add_option(
              "--min-key-frame-fraction", o.graph.min_key_frame_fraction,
              "Extension (0 = the thesis): key frames shorter than this fraction of the frames "
              "are absorbed into their neighbour")
           ->check(CLI::Range(0.0, 1.0))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.min_key_frame_fraction = f.graph.min_key_frame_fraction;
       });
  bind(cmd->add_flag("--local-footprints,!--no-local-footprints", o.graph.local_footprints,
                     "Extension (off = the thesis): a deformed node holds only the triangles its "
                     "components hold during the key frame"),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.local_footprints = f.graph.local_footprints;
       });
  bind(cmd->add_option(
              "--hole-fraction", o.graph.hole_fraction,
              "Extension (0 = the thesis), with --local-footprints: rigid regions up to this "
              "fraction of the triangles touching a deformed node join it")
           ->check(CLI::Range(0.0, 0.999999))
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.hole_fraction = f.graph.hole_fraction;
       });
  bind(cmd->add_flag(
           "--merge-isomorphic-key-frames,!--no-merge-isomorphic-key-frames",
           o.graph.merge_isomorphic_key_frames,
           "Extension (off = the thesis): consecutive key frames with isomorphic graphs become "
           "one"),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->graph.merge_isomorphic_key_frames = f.graph.merge_isomorphic_key_frames;
       });
  bind(
      cmd->add_option("--min-footprint-fraction", o.spatiotemporal.min_footprint_fraction,
                      "Extension (0 = the thesis): drop components whose footprint is smaller than "
                      "this fraction of the triangles")
          ->check(CLI::Range(0.0, 1.0))
          ->capture_default_str(),
      [](const AnalysisOptions& f, AnalysisOptions* t) {
        t->spatiotemporal.min_footprint_fraction = f.spatiotemporal.min_footprint_fraction;
      });
  bind(cmd->add_option(
              "--surface-smoothing", o.strain.surface_smoothing_iterations,
              "Extension (0 = the thesis): Taubin smoothing iterations of every frame before "
              "strains")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.surface_smoothing_iterations = f.strain.surface_smoothing_iterations;
       });
  bind(cmd->add_option("--temporal-smoothing", o.strain.temporal_smoothing_frames,
                       "Extension (0 = the thesis): Gaussian filter of vertex trajectories before "
                       "strains, standard deviation in frames")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.temporal_smoothing_frames = f.strain.temporal_smoothing_frames;
       });
  bind(cmd->add_option("--auto-smoothing-noise", o.strain.auto_smoothing_noise,
                       "Extension (0 = the thesis): choose --temporal-smoothing per animation, the "
                       "least at which the estimated strain noise-to-signal ratio is this or less")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.auto_smoothing_noise = f.strain.auto_smoothing_noise;
       });
  bind(cmd->add_option("--noise-floor", o.strain.noise_floor,
                       "Extension (0 = the thesis): subtract this times the estimated mean noise "
                       "strain from every strain before normalisation")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.noise_floor = f.strain.noise_floor;
       });
  bind(cmd->add_option("--noise-sigma-factor", o.strain.noise_sigma_factor,
                       "Extension (0 = the thesis): normalise strains by a width of at least this "
                       "times twice the estimated mean noise strain")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.noise_sigma_factor = f.strain.noise_sigma_factor;
       });
  bind(cmd->add_option("--rest-frame", o.strain.rest_frame,
                       "Reference frame of the rest-pose strains (temporal segmentation)")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.rest_frame = f.strain.rest_frame;
       });
  bind(cmd->add_option("--frame-rate", o.frame_rate,
                       "Playback rate of the input, frames per second (lags in seconds use it)")
           ->check(CLI::PositiveNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) { t->frame_rate = f.frame_rate; });
  const std::map<std::string, StrainNormalization> normalizations = {
      {"gaussian", StrainNormalization::kGaussian},
      {"thesis", StrainNormalization::kThesisPrinted},
      {"none", StrainNormalization::kNone}};
  bind(cmd->add_option(
              "--normalization", o.strain.normalization,
              "Strain normalization: gaussian (the thesis), thesis (as printed), none (raw)")
           ->transform(CLI::CheckedTransformer(normalizations, CLI::ignore_case))
           ->default_str(NormalizationName(o.strain.normalization)),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.normalization = f.strain.normalization;
       });
  bind(cmd->add_option("--degenerate-ratio", o.strain.degenerate_area_ratio,
                       "Triangles with area below this times the mean frame-0 area get strain 0")
           ->check(CLI::NonNegativeNumber)
           ->capture_default_str(),
       [](const AnalysisOptions& f, AnalysisOptions* t) {
         t->strain.degenerate_area_ratio = f.strain.degenerate_area_ratio;
       });
  return set;
}

}  // namespace gallop::client
