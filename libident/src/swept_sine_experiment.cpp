#include "spm/ident/swept_sine_experiment.h"

#include "spm/sim/frequency_response.h"

namespace spm::ident {

Eigen::VectorXd ExcitationFrequencies(const ExcitationGrid& grid) {
  grid.Validate();
  return grid.even_grid ? Eigen::VectorXd::LinSpaced(grid.points, grid.freq_min_hz, grid.freq_max_hz)
                        : sim::LogSpace(grid.freq_min_hz, grid.freq_max_hz, grid.points);
}

FrfEstimate SweptSineExperiment(const sim::StateSpace& truth, const ExcitationGrid& grid,
                                const sim::SweptSineOptions& sine, const FrfEstimateOptions& estimate,
                                int threads) {
  grid.Validate();
  Require(truth.ts_s > 0.0, "SweptSineExperiment: truth", truth.ts_s, "a discrete truth (ts_s > 0)");
  Require(grid.freq_max_hz < 0.5 / truth.ts_s, "ExcitationGrid::freq_max_hz", grid.freq_max_hz,
          "freq_max_hz < Nyquist = 1 / (2 ts_s)");
  return EstimateFrf(sim::SweptSine(truth, ExcitationFrequencies(grid), sine, nullptr, threads), estimate);
}

}  // namespace spm::ident
