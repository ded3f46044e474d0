#pragma once
// What an experiment stage (`spm-lqr experiment`, `spm-rc experiment`) writes of the simulated
// swept-sine experiment (ident::SweptSineExperiment): frf.csv in the format spm-ident's reader
// takes, and the "experiment" summary of results.json. Header-only: the stages link libident,
// spm_pipeline does not.
#include <nlohmann/json.hpp>
#include <vector>

#include "spm/ident/frf_estimate.h"
#include "spm/pipeline/output.h"
#include "spm/sim/state_space.h"

namespace spm::pipeline {

/// frf.csv as ident::ReadFrfCsv reads it: columns freq_hz, re, im, coherence (one row per
/// measured frequency; FormatCsv writes 17 significant digits, so the reader gets every bit).
/// frf.coherence must hold one value per frequency (an estimate of >= 2 blocks).
inline CsvTable FrfCsvTable(const ident::FrfData& frf) {
  CsvTable t{{"freq_hz", "re", "im", "coherence"}, {{}, {}, {}, {}}};
  for (Eigen::Index k = 0; k < frf.freq_hz.size(); ++k) {
    t.columns[0].push_back(frf.freq_hz(k));
    t.columns[1].push_back(frf.response(k).real());
    t.columns[2].push_back(frf.response(k).imag());
    t.columns[3].push_back(frf.coherence(k));
  }
  return t;
}

/// The "experiment" object of results.json: points, freq_min_hz, freq_max_hz (after the snap to
/// whole periods), ts_s and delay_samples of the measured `truth`, num_blocks, min_coherence and
/// max_rel_std of the estimate.
inline nlohmann::ordered_json ExperimentSummaryJson(const ident::FrfEstimate& estimate, const sim::StateSpace& truth,
                                                    int num_blocks) {
  const ident::FrfData& frf = estimate.frf;
  return {{"points", static_cast<int>(frf.freq_hz.size())},
          {"freq_min_hz", frf.freq_hz.minCoeff()},
          {"freq_max_hz", frf.freq_hz.maxCoeff()},
          {"ts_s", truth.ts_s},
          {"delay_samples", truth.input_delay_samples},
          {"num_blocks", num_blocks},
          {"min_coherence", frf.coherence.minCoeff()},
          {"max_rel_std", estimate.rel_std.maxCoeff()}};
}

}  // namespace spm::pipeline
