#include "spm/plants/npxy100a_stage.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "spm/design/lq/integral_augment.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/design/lq/observer.h"
#include "spm/design/lq/setpoint_tracking.h"
#include "spm/sim/conversions.h"
#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/interconnect.h"
#include "spm/sim/nlopt_run.h"
#include "spm/sim/simulate.h"
#include "spm/sim/step_metrics.h"

namespace spm::plants {

namespace {

using sim::Complex;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

void AddPair(sim::ComplexVector& v, double freq_hz, double zeta) {
  const double w = kTwoPi * freq_hz;
  const Complex s(-zeta * w, w * std::sqrt(1.0 - zeta * zeta));
  v.push_back(s);
  v.push_back(std::conj(s));
}

void RequireList(const std::vector<double>& f, const std::vector<double>& z, const char* fname, const char* zname) {
  Require(f.size() == z.size(), zname, z.size(), std::string("one damping per entry of ") + fname);
  for (double x : f) Require(x > 0.0 && std::isfinite(x), fname, x, "> 0, finite");
  for (double x : z) Require(x > 0.0 && x < 1.0, zname, x, "0 < damping < 1");
}

// Diagonal similarity x = T x' with t_i = (Wc_ii / Wo_ii)^(1/4), so that every state has equal
// controllability and observability Gramian diagonals (Wc' = T^-1 Wc T^-1, Wo' = T Wo T). The
// cascade realisation of ZpkToStateSpace puts the whole gain on C: for the surrogate |C| ~ 1e22
// and B spans 1e-3 .. 1e-25, which ruins eigenvalues of any closed loop built from it (the
// D(z) loop's spectral radius, pole placement on the truth). The Gramian diagonals are summed
// from the impulse responses of (A, B) and (A^T, C^T) (no Lyapunov solve, which the same
// scaling would spoil); iterated because the first pass only fixes the gross scaling.
void BalanceDiagonal(sim::StateSpace& g) {
  const Eigen::Index n = g.A.rows();
  for (int pass = 0; pass < 3; ++pass) {
    Eigen::VectorXd wc = Eigen::VectorXd::Zero(n), wo = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd x = g.B.col(0), y = g.C.row(0).transpose();
    const Eigen::MatrixXd At = g.A.transpose();
    for (int k = 0; k < 50000; ++k) {
      wc += x.cwiseAbs2();
      wo += y.cwiseAbs2();
      x = g.A * x;
      y = At * y;
      if (k > 100 && x.squaredNorm() < 1e-30 * wc.maxCoeff() && y.squaredNorm() < 1e-30 * wo.maxCoeff()) break;
    }
    Eigen::VectorXd t(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      t[i] = (wc[i] > 0.0 && wo[i] > 0.0) ? std::pow(wc[i] / wo[i], 0.25) : 1.0;
      if (!std::isfinite(t[i]) || t[i] <= 0.0) t[i] = 1.0;
    }
    const Eigen::VectorXd ti = t.cwiseInverse();
    g.A = ti.asDiagonal() * g.A * t.asDiagonal();
    g.B = ti.asDiagonal() * g.B;
    g.C = g.C * t.asDiagonal();
  }
}

}  // namespace

void StageSurrogateParams::Validate() const {
  Require(dc_gain_um_per_v != 0.0 && std::isfinite(dc_gain_um_per_v), "StageSurrogateParams::dc_gain_um_per_v",
          dc_gain_um_per_v, "nonzero, finite");
  RequireList(mode_freq_hz, mode_damping, "StageSurrogateParams::mode_freq_hz", "StageSurrogateParams::mode_damping");
  RequireList(zero_freq_hz, zero_damping, "StageSurrogateParams::zero_freq_hz", "StageSurrogateParams::zero_damping");
  Require(real_pole_hz > 0.0, "StageSurrogateParams::real_pole_hz", real_pole_hz, "real_pole_hz > 0");
  Require(real_zero_hz > 0.0, "StageSurrogateParams::real_zero_hz", real_zero_hz, "real_zero_hz > 0");
  Require(rolloff_pole_hz > 0.0, "StageSurrogateParams::rolloff_pole_hz", rolloff_pole_hz, "rolloff_pole_hz > 0");
  Require(sample_time_s > 0.0, "StageSurrogateParams::sample_time_s", sample_time_s, "sample_time_s > 0");
  Require(delay_samples >= 0, "StageSurrogateParams::delay_samples", delay_samples, "delay_samples >= 0");
  Require(zero_freq_hz.size() + 1 <= mode_freq_hz.size() + 2 - 1, "StageSurrogateParams::zero_freq_hz",
          zero_freq_hz.size(), "strictly proper model (fewer zeros than poles)");
}

sim::StateSpace BuildStageSurrogate(const StageSurrogateParams& p) {
  p.Validate();
  sim::Zpk zpk;
  for (size_t i = 0; i < p.mode_freq_hz.size(); ++i) AddPair(zpk.poles, p.mode_freq_hz[i], p.mode_damping[i]);
  zpk.poles.push_back(Complex(-kTwoPi * p.real_pole_hz, 0.0));
  zpk.poles.push_back(Complex(-kTwoPi * p.rolloff_pole_hz, 0.0));
  for (size_t i = 0; i < p.zero_freq_hz.size(); ++i) AddPair(zpk.zeros, p.zero_freq_hz[i], p.zero_damping[i]);
  zpk.zeros.push_back(Complex(-kTwoPi * p.real_zero_hz, 0.0));
  // G(0) = k prod(-z) / prod(-p) = dc gain.
  Complex num(1.0, 0.0), den(1.0, 0.0);
  for (const auto& z : zpk.zeros) num *= -z;
  for (const auto& q : zpk.poles) den *= -q;
  zpk.gain = p.dc_gain_um_per_v * (den / num).real();
  sim::StateSpace g = sim::C2dZoh(sim::ZpkToStateSpace(zpk), p.sample_time_s);
  g.input_delay_samples = p.delay_samples;
  BalanceDiagonal(g);
  return g;
}

double& SurrogateParameter(StageSurrogateParams& p, const std::string& name) {
  if (name == "dc_gain_um_per_v") return p.dc_gain_um_per_v;
  if (name == "real_pole_hz") return p.real_pole_hz;
  if (name == "real_zero_hz") return p.real_zero_hz;
  if (name == "rolloff_pole_hz") return p.rolloff_pole_hz;
  const auto dot = name.find('.');
  if (dot != std::string::npos) {
    const std::string list = name.substr(0, dot);
    std::vector<double>* v = list == "mode_freq_hz"   ? &p.mode_freq_hz
                             : list == "mode_damping" ? &p.mode_damping
                             : list == "zero_freq_hz" ? &p.zero_freq_hz
                             : list == "zero_damping" ? &p.zero_damping
                                                      : nullptr;
    char* end = nullptr;
    const long i = std::strtol(name.c_str() + dot + 1, &end, 10);
    if (v && end && *end == '\0' && i >= 0 && static_cast<size_t>(i) < v->size()) return (*v)[i];
  }
  throw InputError("unknown surrogate parameter", "SurrogateCalibrationOptions::free", name);
}

sim::StateSpace HinfController(double ts_s) {
  // Eq. (1): 0.74736 (z + 1)(z^2 - 1.816 z + 0.8284)(z^2 - 1.959 z + 0.9864)
  //          / ((z + 0.7072)(z - 0.7899)(z - 1)(z^2 - 1.882 z + 0.9019)).
  auto roots = [](double b, double c) {
    const Complex d = std::sqrt(Complex(b * b - 4.0 * c, 0.0));
    return sim::ComplexVector{(-b + d) / 2.0, (-b - d) / 2.0};
  };
  sim::Zpk d;
  d.ts_s = ts_s;
  d.gain = 0.74736;
  d.zeros = {Complex(-1.0, 0.0)};
  for (const auto& z : roots(-1.816, 0.8284)) d.zeros.push_back(z);
  for (const auto& z : roots(-1.959, 0.9864)) d.zeros.push_back(z);
  d.poles = {Complex(-0.7072, 0.0), Complex(0.7899, 0.0), Complex(1.0, 0.0)};
  for (const auto& z : roots(-1.882, 0.9019)) d.poles.push_back(z);
  return sim::ZpkToStateSpace(d);
}

void SurrogateCalibrationOptions::Validate() const {
  Require(free.size() == lower.size(), "SurrogateCalibrationOptions::lower", lower.size(), "one bound per free parameter");
  Require(free.size() == upper.size(), "SurrogateCalibrationOptions::upper", upper.size(), "one bound per free parameter");
  for (size_t i = 0; i < free.size(); ++i) {
    Require(lower[i] < upper[i], "SurrogateCalibrationOptions::upper", upper[i], "upper > lower");
  }
  // Paper values have no default (NaN, every comparison false): these also reject an unset field.
  Require(target_settling_s > 0.0, "SurrogateCalibrationOptions::target_settling_s", target_settling_s,
          "> 0 (required, no default)");
  Require(step_um > 0.0, "SurrogateCalibrationOptions::step_um", step_um, "step_um > 0 (required, no default)");
  Require(target_threshold_um > 0.0, "SurrogateCalibrationOptions::target_threshold_um", target_threshold_um,
          "> 0 (required, no default)");
  Require(breakdown_factor > 1.0, "SurrogateCalibrationOptions::breakdown_factor", breakdown_factor, "> 1");
  Require(samples >= 10, "SurrogateCalibrationOptions::samples", samples, "samples >= 10");
  Require(max_evaluations >= 1, "SurrogateCalibrationOptions::max_evaluations", max_evaluations, ">= 1");
  Require(xtol_rel > 0.0, "SurrogateCalibrationOptions::xtol_rel", xtol_rel, "xtol_rel > 0");
  Require(hinf_output_scale >= 0.0, "SurrogateCalibrationOptions::hinf_output_scale", hinf_output_scale, ">= 0");
}

LinearDesignFacts LinearDesignOn(const sim::StateSpace& g1, const design::PoleRecipeOptions& recipe, double step_um,
                                 int samples) {
  const sim::StateSpace g3 = design::IntegralAugment(sim::AppendDelayStates(g1));
  const design::PolePlacementResult place = design::PlacePoles(g3.A, g3.B, design::RecipePoles(design::BrakerPaoPoleRecipe(g1, recipe)));
  LinearDesignFacts f;
  f.K_aug = place.K;
  design::TrackingController c;
  c.g1 = g1;
  c.L1 = design::DesignObserver(g1).L1;
  c.gain = design::SplitAugmentedGain(place.K);
  const design::ClosedLoopRun run = design::SimulateSetpoints(g1, nullptr, c, {design::StepSegment(c, step_um, samples)});
  f.settling_s = run.settling_time_s[0];
  f.max_abs_du_per_um = run.max_abs_du_v[0] / step_um;
  f.max_abs_u_per_um = run.max_abs_u_v[0] / step_um;
  return f;
}

HinfLoopFacts HinfLoopOn(const sim::StateSpace& g1_with_delay, double output_scale, int samples) {
  Require(output_scale > 0.0, "HinfLoopOn(output_scale)", output_scale, "> 0");
  const sim::StateSpace d = HinfController(g1_with_delay.ts_s);
  sim::StateSpace g = sim::AppendDelayStates(g1_with_delay);
  g.C /= output_scale;
  g.D /= output_scale;
  const sim::StateSpace loop = sim::Feedback(sim::Series(d, g), sim::StaticGain(Eigen::MatrixXd::Identity(1, 1), g.ts_s));
  HinfLoopFacts f;
  for (const auto& p : sim::Poles(loop)) f.max_abs_pole = std::max(f.max_abs_pole, std::abs(p));
  if (f.max_abs_pole < 1.0) {
    const sim::LsimResult r = sim::Lsim(loop, Eigen::MatrixXd::Ones(samples, 1));
    sim::StepLevels levels;
    levels.initial_value = 0.0;
    levels.final_value = 1.0;
    const auto m = sim::StepMetrics(r.t_s, r.y.col(0), levels);
    f.rise_time_s = m.rise_time;
    f.overshoot_pct = m.overshoot_pct;
  }
  return f;
}

SurrogateCalibration CalibrateSurrogate(const StageSurrogateParams& initial, const design::PoleRecipeOptions& recipe,
                                        const SurrogateCalibrationOptions& options, double u_max_v) {
  options.Validate();
  initial.Validate();
  SurrogateCalibration cal;
  cal.params = initial;
  for (const auto& name : options.free) cal.free_values.push_back(SurrogateParameter(cal.params, name));
  const double penalty = 1e3;  // objective when the design fails or never settles
  auto evaluate = [&](const std::vector<double>& x) {
    StageSurrogateParams p = initial;
    for (size_t i = 0; i < x.size(); ++i) SurrogateParameter(p, options.free[i]) = x[i];
    try {
      const LinearDesignFacts f = LinearDesignOn(BuildStageSurrogate(p), recipe, options.step_um, options.samples);
      if (!f.settling_s) return penalty;
      const double e = (*f.settling_s - options.target_settling_s) / options.target_settling_s;
      return e * e;
    } catch (const std::exception&) {
      return penalty;
    }
  };
  if (options.enabled && !options.free.empty()) {
    std::vector<double> x = cal.free_values;
    for (size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i], options.lower[i], options.upper[i]);
    const bool one = x.size() == 1;  // BOBYQA needs >= 2 variables
    nlopt::opt opt(one ? nlopt::LN_COBYLA : nlopt::LN_BOBYQA, static_cast<unsigned>(x.size()));
    opt.set_lower_bounds(options.lower);
    opt.set_upper_bounds(options.upper);
    opt.set_maxeval(options.max_evaluations);
    opt.set_xtol_rel(options.xtol_rel);
    opt.set_stopval(1e-8);
    std::vector<double> step(x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      step[i] = std::max(1e-6, 0.5 * std::min({0.2 * (options.upper[i] - options.lower[i]), x[i] - options.lower[i],
                                               options.upper[i] - x[i]}));
    }
    opt.set_initial_step(step);
    int evals = 0;
    auto fn = [](const std::vector<double>& xv, std::vector<double>&, void* data) {
      auto* pair = static_cast<std::pair<decltype(evaluate)*, int*>*>(data);
      ++*pair->second;
      return (*pair->first)(xv);
    };
    std::pair<decltype(evaluate)*, int*> data{&evaluate, &evals};
    opt.set_min_objective(fn, &data);
    double fval = 0.0;
    cal.solver = sim::RunNlopt(opt, x, fval);
    cal.solver.iterations = evals;
    cal.objective = fval;
    cal.free_values = x;
    for (size_t i = 0; i < x.size(); ++i) SurrogateParameter(cal.params, options.free[i]) = x[i];
  } else {
    cal.solver.native_name = "not_run";
    cal.objective = evaluate(cal.free_values);
  }
  const sim::StateSpace truth = BuildStageSurrogate(cal.params);
  cal.linear = LinearDesignOn(truth, recipe, options.step_um, options.samples);
  {
    design::TrackingController c;
    c.g1 = truth;
    c.L1 = design::DesignObserver(truth).L1;
    c.gain = design::SplitAugmentedGain(cal.linear.K_aug);
    cal.slew_max_v_per_sample =
        CalibrateSlewLimit(truth, c, u_max_v, options.target_threshold_um, options.samples, options.breakdown_factor);
  }
  const double scale = options.hinf_output_scale > 0.0 ? options.hinf_output_scale : cal.params.dc_gain_um_per_v;
  cal.hinf = HinfLoopOn(truth, scale, options.samples);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Ids are given by the stage that writes the table (its rows follow these).
  cal.rows.push_back({"", "linear feedback 0 -> y_ref^1 settling (1 %), simulation", "Table I, Sec. III-B",
                      options.target_settling_s, cal.linear.settling_s.value_or(nan), "s",
                      options.enabled ? "target_settling_s" : ""});
  cal.rows.push_back({"", "D(z) of eq. (1) closed loop stable: spectral radius < 1", "Fig. 3, eq. (1)", 1.0,
                      cal.hinf.max_abs_pole, "", ""});
  return cal;
}

double CalibrateSlewLimit(const design::TrackingPlant& plant, const design::TrackingController& controller, double u_max_v,
                          double threshold, int samples, double breakdown_factor) {
  Require(threshold > 0.0, "CalibrateSlewLimit(threshold)", threshold, "> 0");
  const design::ClosedLoopRun linear =
      design::SimulateSetpoints(plant, nullptr, controller, {design::StepSegment(controller, threshold, samples)});
  const double reference = linear.settling_time_s[0].value_or(samples * controller.g1.ts_s);
  auto broken = [&](double slew) {
    const auto chain = sim::MakeSaturationSlewChain(u_max_v, slew);
    const design::ClosedLoopRun run =
        design::SimulateSetpoints(plant, chain.get(), controller, {design::StepSegment(controller, threshold, samples)});
    return !run.settling_time_s[0] || *run.settling_time_s[0] > breakdown_factor * reference;
  };
  double hi = std::max(linear.max_abs_du_v[0], 1e-12);  // never limited
  double lo = 1e-3 * hi;                                // surely broken
  if (!broken(lo)) return lo;
  for (int it = 0; it < 40 && hi / lo > 1.0 + 1e-4; ++it) {
    const double mid = std::sqrt(lo * hi);
    (broken(mid) ? lo : hi) = mid;
  }
  return hi;
}

}  // namespace spm::plants
