// Design sections of spm-lqr (lqr_sections.h): III-B placement, observer, inverse LQR.
#include <random>

#include "given_model.h"
#include "lqr_json.h"
#include "lqr_sections.h"
#include "spm/design/lq/braker_pao_recipe.h"
#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/inverse_lqr.h"
#include "spm/sim/conversions.h"
#include "spm/sim/simulate.h"

namespace spm::lqr_stage {

design::PolePlacementResult PlaceRecipe(const Identified& id, const design::PoleRecipeOptions& recipe,
                                        const std::string& model_where, Json& results, pipeline::OutputDir& out) {
  const sim::StateSpace& g1 = id.g1;
  const sim::StateSpace g3 = design::IntegralAugment(id.g2);
  const auto recipe_poles =
      BlamingGivenModel(model_where, "III-B pole recipe on G_1", [&] { return design::BrakerPaoPoleRecipe(g1, recipe); });
  const design::PolePlacementResult place =
      BlamingGivenModel(model_where, "III-B placement on (Phi_aug, Gamma_aug) of G_3",
                        [&] { return design::PlacePoles(g3.A, g3.B, design::RecipePoles(recipe_poles)); });
  Json rp = Json::array();
  for (const auto& p : recipe_poles) {
    rp.push_back({{"open_loop", pipeline::ComplexToJson(p.open_loop)},
                  {"closed_loop", pipeline::ComplexToJson(p.closed_loop)}, {"rule", p.rule}});
  }
  results["place"] = {{"k", pipeline::MatrixToJson(place.K)},
                      {"requested_poles", pipeline::ComplexListToJson(place.requested)},
                      {"achieved_poles", pipeline::ComplexListToJson(place.achieved)},
                      {"max_relative_error", place.max_relative_error},
                      {"eigenvector_condition", place.eigenvector_condition},
                      {"gain_norm", place.gain_norm},
                      {"recipe", rp}};
  // Fig. 4: kind 0 pole of G_3, 1 zero of G_1, 2 requested.
  WritePoleZeroCsvs(out, "pole_zero_g3", {sim::Poles(g3), sim::TransmissionZerosQz(g1), place.requested});
  return place;
}

design::ObserverDesign DesignObserverSection(const sim::StateSpace& g1, const sim::StateSpace& truth,
                                             const LqrConfig& c, const std::string& model_where, Json& results) {
  const design::ObserverDesign obs = BlamingGivenModel(model_where, "observer: DARE of the dual of G_1",
                                                       [&] { return design::DesignObserver(g1, c.observer); });
  std::mt19937_64 rng(c.estimator_check.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::VectorXd u(c.estimator_check.samples);
  for (auto& x : u) x = normal(rng);
  const Eigen::VectorXd y = sim::Lsim(truth, u).y.col(0);
  const double mismatch = design::EstimatorMismatch(g1, obs.L1, u, y);
  const design::EstimatorCost cost = design::EstimatorMultiplies(g1.NumStates(), g1.input_delay_samples);
  results["observer"] = {{"l1", pipeline::VectorToJson(obs.L1)},
                         {"dare_residual", obs.dare.residual},
                         {"dare_status", design::ToString(obs.dare.status)},
                         {"dare_method", obs.dare.method_used},
                         {"dare_solver", pipeline::SolverReportToJson(obs.dare.Report())},
                         {"estimator_poles", pipeline::ComplexListToJson(obs.estimator_poles)},
                         {"structured_vs_full_max_rel_diff", mismatch},
                         {"check_samples", c.estimator_check.samples},
                         {"multiplies_full", cost.full},
                         {"multiplies_structured", cost.structured}};
  return obs;
}

namespace {

Json InverseLqrPathJson(const design::InverseLqrPath& p) {
  return Json{{"ran", p.ran}, {"k_residual_rel", p.k_residual_rel}, {"riccati_residual", p.riccati_residual},
              {"solver_return_code", p.solver.native_code}, {"solver_status", p.solver.native_name},
              {"iterations", p.solver.iterations}, {"poles", pipeline::ComplexListToJson(p.poles)},
              {"solver", pipeline::SolverReportToJson(p.solver)}};
}

}  // namespace

design::InverseLqrResult InverseLqrSection(const sim::StateSpace& g1, const LqrConfig& c,
                                           const std::string& model_where, Json& results, pipeline::OutputDir& out) {
  const sim::ComplexVector lqr_poles =
      BlamingGivenModel(model_where, "LQR pole recipe on G_1", [&] { return design::LqrRecipePoles(g1, c.recipe); });
  const design::PolePlacementResult lqr_place =
      BlamingGivenModel(model_where, "placement on (A, B) of G_1", [&] { return design::PlacePoles(g1.A, g1.B, lqr_poles); });
  const design::InverseLqrResult inv = BlamingGivenModel(
      model_where, "inverse LQR of K_lqr on G_1", [&] { return design::InverseLqr(g1.A, g1.B, lqr_place.K, c.inverse_lqr); });
  // Fig. 7: poles of G_1 (kind 0), its zeros (1), the requested eig(A - B K_lqr) (2) and the
  // eigenvalues the found (Q, R) place (3).
  WritePoleZeroCsvs(out, "pole_zero_lqr", {sim::Poles(g1), sim::TransmissionZerosQz(g1), inv.requested_poles, inv.poles});
  results["inverse_lqr"] = {{"status", design::ToString(inv.status)},
                            {"reachable", inv.status == design::InverseLqrStatus::kReachable},
                            {"message", inv.message},
                            {"best_path", inv.best_path},
                            {"q", pipeline::MatrixToJson(inv.Q)},
                            {"r", inv.R(0, 0)},
                            {"k_residual_rel", inv.k_residual_rel},
                            {"k_lqr", pipeline::MatrixToJson(lqr_place.K)},
                            {"k_closest", pipeline::MatrixToJson(inv.K)},
                            {"requested_poles", pipeline::ComplexListToJson(inv.requested_poles)},
                            {"achieved_poles", pipeline::ComplexListToJson(inv.poles)},
                            {"lmi39_certified", inv.lmi39_certified},
                            {"ipopt", InverseLqrPathJson(inv.ipopt)},
                            {"nlopt", InverseLqrPathJson(inv.nlopt)}};
  return inv;
}

}  // namespace spm::lqr_stage
