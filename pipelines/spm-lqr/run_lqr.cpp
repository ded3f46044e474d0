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
  const bool given = !c.ident.model_file.empty();
  const std::string model_where = given ? config.Where("ident.model_file") : "";
  std::optional<sim::StateSpace> given_g1;
  if (given) {
    given_g1 = ReadGivenG1(config, c.ident, c.surrogate.sample_time_s, c.surrogate.delay_samples,
                           c.observer.riccati.pbh_tol, c.observer.riccati.boundary_tol);
  }

  pipeline::Progress progress("spm-lqr", "afm_clqr pipeline", 7, options.quiet);
  Json results = pipeline::StartResults("spm-lqr run", config.Resolved());
  pipeline::OutputDir out(options.out_dir);

  // 1. Truth surrogate and its calibration.
  const plants::SurrogateCalibration cal =
      plants::CalibrateSurrogate(c.surrogate, c.recipe, c.calibration, c.actuator.u_max_v);
  const sim::StateSpace truth = plants::BuildStageSurrogate(cal.params);
  const auto actuator = sim::MakeSaturationSlewChain(c.actuator.u_max_v, c.actuator.slew_max_v_per_sample);
  progress.Update(1);

  // 2. Identification, or the given G_1 (the truth still plays "experiment"); G_1 must have a
  // steady state (no pole at z = 1, nonzero DC gain) for the setpoints: checked here, naming the
  // model file. Whether the setpoints fit the saturation is the constrained LQR's check (step 6).
  const Identified id = given ? FromGivenModel(*given_g1) : IdentifyOnTruth(truth, c.ident);
  WriteIdentification(id, truth, c, config, model_where, results, out);
  BlamingGivenModel(model_where, "steady state of G_1", [&] { return design::SteadyStateOf(id.g1, c.clqr.setpoints_um[0]); });
  progress.Update(2);

  // 3. Integral augmentation (8)-(12), III-B recipe, robust placement; observer (Sec. III-B) and
  // the estimator check (Sec. III-A).
  const design::PolePlacementResult place = PlaceRecipe(id, c.recipe, model_where, results, out);
  const design::ObserverDesign obs = DesignObserverSection(id.g1, truth, c, model_where, results);
  progress.Update(3);

  // 4. Linear feedback on the sequence, sim and experiment; the first-step sweep.
  const design::TrackingController controller{id.g1, obs.L1, design::SplitAugmentedGain(place.K)};
  const LinearFeedback linear = RunLinearFeedback(truth, *actuator, controller, c, results, out);
  progress.Update(4);

  // 5. Inverse LQR (37)-(39) from K_lqr placed on G_1 with the real pole-zero cancellation (Fig. 7).
  const design::InverseLqrResult inv = InverseLqrSection(id.g1, c, model_where, results, out);
  progress.Update(5);

  // 6. Constrained LQR per move and trajectory tracking (34)-(35), switching after N.
  const ClqrTracking clqr = RunClqrTracking(truth, *actuator, controller, inv, c, config, results, out);
  progress.Update(6);

  // 7. Table I mirror and the surrogate's target-versus-achieved table.
  results["settling"] = SettlingJson(linear, clqr, c);
  WriteSurrogate(cal, linear, clqr, c, config, results);
  results["controllers"] = WriteLqrControllers(controller, clqr.segments, c, "spm-lqr run", options.config_path, out);
  out.Commit(results);
  progress.Update(7);
  progress.Finish();
}

}  // namespace spm::lqr_stage
