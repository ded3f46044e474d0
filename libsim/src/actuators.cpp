#include "spm/sim/actuators.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "spm/sim/interconnect.h"

namespace spm::sim {

namespace {
double Play(double u, double r, double p) { return std::max(u - r, std::min(u + r, p)); }
double Sign(double x) { return (x > 0.0) - (x < 0.0); }
}  // namespace

// ---------------------------------------------------------------------------- Actuator
StateSpace Actuator::LinearRealization() const {
  throw InputError("actuator element is not linear", fmt::format("{} LinearRealization", Name()),
                   "a linear element (creep)");
}

double ZeroOrderHoldSplit::HeldOutput(double t, double u, const double* z) const {
  for (size_t i = 0; i < held.size(); ++i) u = held[i]->Output(t, u, z + held_offsets[i]);
  return u;
}

ZeroOrderHoldSplit SplitForZeroOrderHold(const Actuator& actuator) {
  ZeroOrderHoldSplit split;
  split.linear = StaticGain(Eigen::MatrixXd::Identity(1, 1));
  bool in_linear = false;
  int offset = 0;
  for (const Actuator* e : actuator.Elements()) {
    const HeldIntervalForm form = e->HeldForm();
    const std::string where = fmt::format("exact_zoh actuator element {}", e->Name());
    Require(form != HeldIntervalForm::kNone, where, "output varies within a held interval",
            "held-constant or linear elements (no finite slew rate)");
    Require(!(in_linear && form == HeldIntervalForm::kConstant), where, "after a linear element",
            "held-constant elements before the linear ones (hysteresis before creep)");
    if (form == HeldIntervalForm::kConstant) {
      split.held.push_back(e);
      split.held_offsets.push_back(offset);
      split.held_states += e->NumStates();
    } else {
      split.linear = Series(split.linear, e->LinearRealization());
      in_linear = true;
    }
    offset += e->NumStates();
  }
  return split;
}

// ---------------------------------------------------------------------------- Saturation
Saturation::Saturation(const SaturationOptions& options) : options_(options) { options_.Validate(); }

double Saturation::RestOutput(double u0) const { return std::clamp(u0, -options_.u_max_v, options_.u_max_v); }

double Saturation::Step(double u, double) { return std::clamp(u, -options_.u_max_v, options_.u_max_v); }

double Saturation::Output(double, double u, const double*) const {
  return std::clamp(u, -options_.u_max_v, options_.u_max_v);
}

double Saturation::OutputRate(double, double u, double u_dot, const double*) const {
  if (u >= options_.u_max_v && u_dot >= 0.0) return 0.0;
  if (u <= -options_.u_max_v && u_dot <= 0.0) return 0.0;
  return u_dot;
}

// ---------------------------------------------------------------------------- SlewRateLimit
SlewRateLimit::SlewRateLimit(const SlewRateLimitOptions& options) : options_(options) {
  options_.Validate();
}

void SlewRateLimit::Reset(double u0) {
  v_anchor_ = u0;
  t_anchor_ = -std::numeric_limits<double>::infinity();
}

double SlewRateLimit::RestOutput(double u0) const { return u0; }

double SlewRateLimit::Step(double u, double ts_s) {
  Require(ts_s > 0.0, "SlewRateLimit::Step ts_s", ts_s, "ts_s > 0");
  const double max_delta = std::min(options_.max_delta_v_per_sample, options_.max_rate_v_per_s * ts_s);
  const double change = u - v_anchor_;
  v_anchor_ = std::abs(change) <= max_delta ? u : v_anchor_ + Sign(change) * max_delta;
  return v_anchor_;
}

void SlewRateLimit::BeginInterval(double t0, double u_before, double, double*) {
  v_anchor_ = Output(t0, u_before, nullptr);
  t_anchor_ = t0;
}

double SlewRateLimit::Output(double t, double u, const double*) const {
  const double rate = options_.max_rate_v_per_s;
  if (std::isinf(rate)) return u;
  const double max_move = rate * std::max(0.0, t - t_anchor_);  // inf before the first edge
  const double change = u - v_anchor_;
  return std::abs(change) <= max_move ? u : v_anchor_ + Sign(change) * max_move;
}

double SlewRateLimit::OutputRate(double t, double u, double u_dot, const double*) const {
  const double rate = options_.max_rate_v_per_s;
  const double v = Output(t, u, nullptr);
  if (v != u) return rate * Sign(u - v);
  return std::clamp(u_dot, -rate, rate);
}

HeldIntervalForm SlewRateLimit::HeldForm() const {
  return std::isinf(options_.max_rate_v_per_s) ? HeldIntervalForm::kConstant : HeldIntervalForm::kNone;
}

// ---------------------------------------------------------------------------- Bouc-Wen
BoucWenHysteresis::BoucWenHysteresis(const BoucWenOptions& options) : options_(options) {
  options_.Validate();
}

void BoucWenHysteresis::Reset(double u0) {
  h_ = 0.0;
  u_prev_ = u0;
}

double BoucWenHysteresis::RestOutput(double u0) const { return options_.d * u0; }

double BoucWenHysteresis::Slope(double h, double direction) const {
  const double abs_h = std::abs(h);
  const double pow_n1 = options_.n == 1.0 ? 1.0 : std::pow(abs_h, options_.n - 1.0);
  return options_.alpha * options_.d -
         (options_.beta * direction * h * pow_n1 + options_.gamma * abs_h * pow_n1);
}

namespace {
// dh/dq = c - k h over a distance q along the input path, from h0 (exact).
double LinearSegment(double h0, double c, double k, double q) {
  if (k == 0.0) return h0 + c * q;
  return h0 - (c / k - h0) * std::expm1(-k * q);
}
}  // namespace

double BoucWenHysteresis::IntegratePath(double h, double u_from, double u_to) const {
  const double du = u_to - u_from;
  if (du == 0.0) return h;
  const double dir = Sign(du);
  if (options_.n == 1.0) {
    // Exact: with q = |u - u_from| and s = sgn(du), dh/dq = s alpha d - beta h - s gamma |h| is
    // linear on each side of h = 0 (k = beta + s gamma for h >= 0, beta - s gamma for h < 0) and
    // crosses h = 0 at most once; RK4 would lose its order at that kink.
    const double c = dir * options_.alpha * options_.d;
    double q = std::abs(du);
    bool positive = h > 0.0 || (h == 0.0 && c > 0.0);
    double k = positive ? options_.beta + dir * options_.gamma : options_.beta - dir * options_.gamma;
    if (h != 0.0) {
      double q_cross = std::numeric_limits<double>::infinity();
      if (k == 0.0) {
        if (c != 0.0 && -h / c > 0.0) q_cross = -h / c;
      } else {
        const double h_inf = c / k;
        if (positive ? h_inf < 0.0 : h_inf > 0.0) q_cross = std::log1p(-h / h_inf) / k;
      }
      if (q_cross < q) {
        q -= q_cross;
        h = 0.0;
        positive = !positive;
        k = positive ? options_.beta + dir * options_.gamma : options_.beta - dir * options_.gamma;
      }
    }
    return LinearSegment(h, c, k, q);
  }
  // n > 1: the right-hand side is C^1 in h, RK4 in u with steps <= path_step_v.
  const double steps = std::ceil(std::abs(du) / options_.path_step_v);
  const double step = du / steps;
  const long num = static_cast<long>(steps);
  for (long i = 0; i < num; ++i) {
    const double k1 = Slope(h, dir);
    const double k2 = Slope(h + 0.5 * step * k1, dir);
    const double k3 = Slope(h + 0.5 * step * k2, dir);
    const double k4 = Slope(h + step * k3, dir);
    h += step / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return h;
}

double BoucWenHysteresis::Step(double u, double) {
  h_ = IntegratePath(h_, u_prev_, u);
  u_prev_ = u;
  return options_.d * u - h_;
}

void BoucWenHysteresis::InitialStates(double, double* z) const { z[0] = 0.0; }

void BoucWenHysteresis::BeginInterval(double, double u_before, double u_after, double* z) {
  z[0] = IntegratePath(z[0], u_before, u_after);
}

double BoucWenHysteresis::Output(double, double u, const double* z) const { return options_.d * u - z[0]; }

void BoucWenHysteresis::Derivatives(double, double, double u_dot, const double* z, double* z_dot) const {
  z_dot[0] = u_dot == 0.0 ? 0.0 : u_dot * Slope(z[0], Sign(u_dot));
}

double BoucWenHysteresis::OutputRate(double t, double u, double u_dot, const double* z) const {
  double h_dot = 0.0;
  Derivatives(t, u, u_dot, z, &h_dot);
  return options_.d * u_dot - h_dot;
}

// ---------------------------------------------------------------------------- Prandtl-Ishlinskii
PrandtlIshlinskiiHysteresis::PrandtlIshlinskiiHysteresis(const PrandtlIshlinskiiOptions& options)
    : options_(options) {
  options_.Validate();
  plays_.assign(options_.thresholds_v.size(), 0.0);
}

void PrandtlIshlinskiiHysteresis::Reset(double u0) { std::fill(plays_.begin(), plays_.end(), u0); }

double PrandtlIshlinskiiHysteresis::RestOutput(double u0) const {
  double sum = 0.0;
  for (double w : options_.weights) sum += w * u0;
  return sum;
}

void PrandtlIshlinskiiHysteresis::Advance(double u) {
  for (size_t i = 0; i < plays_.size(); ++i) plays_[i] = Play(u, options_.thresholds_v[i], plays_[i]);
}

double PrandtlIshlinskiiHysteresis::Step(double u, double) {
  Advance(u);
  double v = 0.0;
  for (size_t i = 0; i < plays_.size(); ++i) v += options_.weights[i] * plays_[i];
  return v;
}

void PrandtlIshlinskiiHysteresis::BeginInterval(double, double u_before, double u_after, double*) {
  Advance(u_before);
  Advance(u_after);
}

double PrandtlIshlinskiiHysteresis::Output(double, double u, const double*) const {
  double v = 0.0;
  for (size_t i = 0; i < plays_.size(); ++i) {
    v += options_.weights[i] * Play(u, options_.thresholds_v[i], plays_[i]);
  }
  return v;
}

double PrandtlIshlinskiiHysteresis::OutputRate(double, double u, double u_dot, const double*) const {
  double rate = 0.0;
  for (size_t i = 0; i < plays_.size(); ++i) {
    const double r = options_.thresholds_v[i];
    const double p = Play(u, r, plays_[i]);
    if ((p == u - r && u_dot > 0.0) || (p == u + r && u_dot < 0.0)) rate += options_.weights[i] * u_dot;
  }
  return rate;
}

// ---------------------------------------------------------------------------- LogCreep
LogCreep::LogCreep(const LogCreepOptions& options) : options_(options) {
  options_.Validate();
  const int m = options_.modes_per_decade;
  const int last = static_cast<int>(std::lround(m * std::log10(options_.tau_max_s / options_.tau_min_s)));
  for (int i = 0; i <= last; ++i) {
    tau_s_.push_back(options_.tau_min_s * std::pow(10.0, static_cast<double>(i) / m));
  }
  gain_ = options_.gamma_per_decade / m;
  w_.assign(tau_s_.size(), 0.0);
}

void LogCreep::Reset(double u0) { std::fill(w_.begin(), w_.end(), u0); }

double LogCreep::RestOutput(double u0) const { return u0 * (1.0 + gain_ * static_cast<double>(tau_s_.size())); }

double LogCreep::Step(double u, double ts_s) {
  Require(ts_s > 0.0, "LogCreep::Step ts_s", ts_s, "ts_s > 0");
  double v = u;
  for (size_t i = 0; i < w_.size(); ++i) {
    v += gain_ * w_[i];
    const double one_minus_a = -std::expm1(-ts_s / tau_s_[i]);
    w_[i] += one_minus_a * (u - w_[i]);
  }
  return v;
}

void LogCreep::InitialStates(double u0, double* z) const {
  for (size_t i = 0; i < tau_s_.size(); ++i) z[i] = u0;
}

double LogCreep::Output(double, double u, const double* z) const {
  double v = u;
  for (size_t i = 0; i < tau_s_.size(); ++i) v += gain_ * z[i];
  return v;
}

double LogCreep::OutputRate(double, double u, double u_dot, const double* z) const {
  double rate = u_dot;
  for (size_t i = 0; i < tau_s_.size(); ++i) rate += gain_ * (u - z[i]) / tau_s_[i];
  return rate;
}

void LogCreep::Derivatives(double, double u, double, const double* z, double* z_dot) const {
  for (size_t i = 0; i < tau_s_.size(); ++i) z_dot[i] = (u - z[i]) / tau_s_[i];
}

StateSpace LogCreep::LinearRealization() const {
  const int n = NumStates();
  StateSpace out;
  out.A = Eigen::MatrixXd::Zero(n, n);
  out.B.resize(n, 1);
  out.C = Eigen::MatrixXd::Constant(1, n, gain_);
  out.D = Eigen::MatrixXd::Identity(1, 1);
  for (int i = 0; i < n; ++i) {
    out.A(i, i) = -1.0 / tau_s_[i];
    out.B(i, 0) = 1.0 / tau_s_[i];
  }
  return out;
}

// ---------------------------------------------------------------------------- ActuatorChain
ActuatorChain::ActuatorChain(std::vector<std::unique_ptr<Actuator>> elements)
    : elements_(std::move(elements)) {
  for (size_t i = 0; i < elements_.size(); ++i) {
    Require(elements_[i] != nullptr, "ActuatorChain element", i, "non-null elements");
    offsets_.push_back(num_states_);
    num_states_ += elements_[i]->NumStates();
  }
}

ActuatorChain::ActuatorChain(const ActuatorChain& other)
    : offsets_(other.offsets_), num_states_(other.num_states_) {
  for (const auto& e : other.elements_) elements_.push_back(e->Clone());
}

void ActuatorChain::Reset(double u0) {
  for (auto& e : elements_) {
    e->Reset(u0);
    u0 = e->RestOutput(u0);
  }
}

double ActuatorChain::RestOutput(double u0) const {
  for (const auto& e : elements_) u0 = e->RestOutput(u0);
  return u0;
}

double ActuatorChain::Step(double u, double ts_s) {
  for (auto& e : elements_) u = e->Step(u, ts_s);
  return u;
}

void ActuatorChain::InitialStates(double u0, double* z) const {
  for (size_t i = 0; i < elements_.size(); ++i) {
    elements_[i]->InitialStates(u0, z + offsets_[i]);
    u0 = elements_[i]->RestOutput(u0);
  }
}

void ActuatorChain::BeginInterval(double t0, double u_before, double u_after, double* z) {
  for (size_t i = 0; i < elements_.size(); ++i) {
    double* zi = z + offsets_[i];
    const double v_before = elements_[i]->Output(t0, u_before, zi);  // old interval, at t0
    elements_[i]->BeginInterval(t0, u_before, u_after, zi);
    const double v_after = elements_[i]->Output(t0, u_after, zi);
    u_before = v_before;
    u_after = v_after;
  }
}

double ActuatorChain::Output(double t, double u, const double* z) const {
  for (size_t i = 0; i < elements_.size(); ++i) u = elements_[i]->Output(t, u, z + offsets_[i]);
  return u;
}

double ActuatorChain::OutputRate(double t, double u, double u_dot, const double* z) const {
  for (size_t i = 0; i < elements_.size(); ++i) {
    const double* zi = z + offsets_[i];
    const double rate = elements_[i]->OutputRate(t, u, u_dot, zi);
    u = elements_[i]->Output(t, u, zi);
    u_dot = rate;
  }
  return u_dot;
}

void ActuatorChain::Derivatives(double t, double u, double u_dot, const double* z, double* z_dot) const {
  for (size_t i = 0; i < elements_.size(); ++i) {
    const double* zi = z + offsets_[i];
    elements_[i]->Derivatives(t, u, u_dot, zi, z_dot + offsets_[i]);
    if (i + 1 < elements_.size()) {
      const double rate = elements_[i]->OutputRate(t, u, u_dot, zi);
      u = elements_[i]->Output(t, u, zi);
      u_dot = rate;
    }
  }
}

HeldIntervalForm ActuatorChain::HeldForm() const {
  const std::vector<const Actuator*> all = Elements();
  const auto every = [&all](HeldIntervalForm f) {
    return std::all_of(all.begin(), all.end(), [f](const Actuator* e) { return e->HeldForm() == f; });
  };
  if (every(HeldIntervalForm::kConstant)) return HeldIntervalForm::kConstant;
  if (every(HeldIntervalForm::kLinear)) return HeldIntervalForm::kLinear;
  return HeldIntervalForm::kNone;
}

StateSpace ActuatorChain::LinearRealization() const {
  StateSpace out = StaticGain(Eigen::MatrixXd::Identity(1, 1));
  for (const Actuator* e : Elements()) out = Series(out, e->LinearRealization());
  return out;
}

std::vector<const Actuator*> ActuatorChain::Elements() const {
  std::vector<const Actuator*> out;
  for (const auto& e : elements_) {
    const std::vector<const Actuator*> inner = e->Elements();
    out.insert(out.end(), inner.begin(), inner.end());
  }
  return out;
}

std::unique_ptr<Actuator> MakeSaturationSlewChain(double u_max_v, double slew_max_v_per_sample) {
  SaturationOptions sat;
  sat.u_max_v = u_max_v;
  SlewRateLimitOptions slew;
  slew.max_delta_v_per_sample = slew_max_v_per_sample;
  std::vector<std::unique_ptr<Actuator>> elements;
  elements.push_back(std::make_unique<Saturation>(sat));
  elements.push_back(std::make_unique<SlewRateLimit>(slew));
  return std::make_unique<ActuatorChain>(std::move(elements));
}

}  // namespace spm::sim
