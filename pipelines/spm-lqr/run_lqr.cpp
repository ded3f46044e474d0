#include "run_lqr.h"

#include <optional>

#include "given_model.h"
#include "lqr_config.h"
#include "lqr_controllers.h"
#include "lqr_sections.h"
#include "spm/pipeline/json_io.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/progress.h"

namespace spm::lqr_stage {

void RunLqr(const pipeline::CommonOptions& options) {
  auto config = options.LoadConfig();
  const LqrConfig c = BindLqrConfig(config);
  // A given G_1 (ident.model_file) is read and checked on entry, before the calibration runs.
  const bool given = c.ident.given.Given();
  const std::string model_where = given ? config.Where("ident.model_file") : "";
  std::optional<GivenG1> given_g1;
  if (given) {
    given_g1 = ReadGivenG1(config, c.ident, c.surrogate.sample_time_s, c.surrogate.delay_samples,
                           c.observer.riccati.pbh_tol, c.observer.riccati.boundary_tol);
  }
  // The margins against the measurement: run's own experiment, or with a given G_1 ident.frf_file.
  Require(given || c.ident.frf_file.empty(), config.Where("ident.frf_file"), c.ident.frf_file,
          "empty unless ident.model_file is given (spm-lqr run measures the FRF it identifies from)");
  const std::optional<ident::FrfData> given_frf =
      c.ident.frf_file.empty() ? std::nullopt : std::optional(ReadGivenFrf(config, c.ident, c.surrogate.sample_time_s));

  pipeline::Progress progress("spm-lqr", "afm_clqr pipeline", 7, options.quiet);
  Json results = pipeline::StartResults("spm-lqr run", config.Resolved());
  pipeline::OutputDir out(options.out_dir);

  // 1. Truth surrogate and its calibration.
  const plants::SurrogateCalibration cal =
      plants::CalibrateSurrogate(c.surrogate, c.recipe, c.calibration, c.actuator.u_max_v);
  const sim::StateSpace truth = plants::BuildStageSurrogate(cal.params);
  progress.Update(1);

  // 2.-7. Identification (or the given G_1; the truth still plays "experiment"), design and
  // tracking (DesignAndTrack); then the surrogate's target-versus-achieved table.
  const Identified id = given ? FromGivenModel(*given_g1, given_frf) : IdentifyOnTruth(truth, c.ident);
  const DesignOutcome design =
      DesignAndTrack(id, truth, truth, c, config, model_where, c.calibration.enabled, progress, results, out);
  WriteSurrogate(SurrogateCalibrationJson(cal, c), design.linear, design.clqr, c, config, results);
  results["controllers"] =
      WriteLqrControllers(design.controller, design.clqr.segments, c, "spm-lqr run", options.config_path, out);
  out.Commit(results);
  progress.Update(7);
  progress.Finish();
}

DesignOutcome DesignAndTrack(const Identified& id, const sim::StateSpace& truth, const design::TrackingPlant& experiment,
                             const LqrConfig& c,
                             const pipeline::Config& config, const std::string& model_where, bool calibrated,
                             pipeline::Progress& progress, Json& results, pipeline::OutputDir& out) {
  const auto actuator = sim::MakeSaturationSlewChain(c.actuator.u_max_v, c.actuator.slew_max_v_per_sample);
  // 2. G_1 must have a steady state (no pole at z = 1, nonzero DC gain) for the setpoints:
  // checked here, naming the model file. Whether the setpoints fit the saturation is the
  // constrained LQR's check (step 6).
  WriteIdentification(id, truth, c, config, model_where, results, out);
  BlamingGivenModel(model_where, "steady state of G_1", [&] { return design::SteadyStateOf(id.g1, c.clqr.setpoints_um[0]); });
  progress.Update(2);

  // 3. Integral augmentation (8)-(12), III-B recipe, robust placement; observer (Sec. III-B) and
  // the estimator check (Sec. III-A).
  DesignOutcome d;
  d.place = PlaceRecipe(id, c.recipe, model_where, results, out);
  d.observer = DesignObserverSection(id.g1, truth, c, model_where, results);
  progress.Update(3);

  // 4. Linear feedback on the sequence, sim and experiment; the first-step sweep.
  d.controller = design::TrackingController{id.g1, d.observer.L1, design::SplitAugmentedGain(d.place.K)};
  d.linear = RunLinearFeedback(experiment, *actuator, d.controller, c, results, out);
  results["margins"] = MarginsSection(d.controller, id, c, config);
  progress.Update(4);

  // 5. Inverse LQR (37)-(39) from K_lqr placed on G_1 with the real pole-zero cancellation (Fig. 7).
  d.inverse_lqr = InverseLqrSection(id.g1, c, model_where, results, out);
  progress.Update(5);

  // 6. Constrained LQR per move and trajectory tracking (34)-(35), switching after N.
  d.clqr = RunClqrTracking(experiment, *actuator, d.controller, d.inverse_lqr, c, config, results, out);
  progress.Update(6);

  // 7. Table I mirror.
  results["settling"] = SettlingJson(d.linear, d.clqr, c, calibrated);
  return d;
}

}  // namespace spm::lqr_stage
