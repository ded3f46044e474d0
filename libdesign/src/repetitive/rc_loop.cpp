#include "spm/design/repetitive/rc_loop.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <utility>

#include "spm/sim/discretize.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

namespace {

void RequireDiscreteSisoPlant(const sim::StateSpace& plant, double ts, const char* where) {
  sim::Validate(plant, where);
  if (!plant.IsDiscrete()) {
    throw InputError("the plant must be a discrete model", fmt::format("{}.ts_s", where),
                     ErrorValue(plant.ts_s));
  }
  if (plant.NumInputs() != 1 || plant.NumOutputs() != 1) {
    throw InputError("the plant must be SISO", where,
                     fmt::format("{} outputs x {} inputs", plant.NumOutputs(), plant.NumInputs()));
  }
  if (std::abs(plant.ts_s - ts) > 1e-12 * ts) {
    throw InputError("plant and controller sample times differ", fmt::format("{}.ts_s", where),
                     fmt::format("{} s vs {} s", plant.ts_s, ts));
  }
}

}  // namespace

QFilter DesignQFilter(double cutoff_hz, double sample_time_s) {
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "DesignQFilter(sample_time_s)", sample_time_s,
          "sample_time_s > 0");
  const double nyquist_hz = 0.5 / sample_time_s;
  Require(std::isfinite(cutoff_hz) && cutoff_hz > 0.0 && cutoff_hz < nyquist_hz, "rc.q_cutoff_hz", cutoff_hz,
          fmt::format("0 < q_cutoff_hz < Nyquist = {} Hz", nyquist_hz));
  const double theta = 2.0 * std::numbers::pi * cutoff_hz * sample_time_s;
  // c - 1 = 1 - cos(theta) = 2 sin^2(theta/2), computed without cancellation for small theta.
  const double sh = std::sin(0.5 * theta);
  const double cm1 = 2.0 * sh * sh;
  const double c = 1.0 + cm1;
  const double root = std::sqrt(cm1 * (c + 1.0));  // sqrt(c^2 - 1)
  const double p = 1.0 / (c + root);                // = c - sqrt(c^2 - 1), the root in (0, 1)
  QFilter q;
  q.b = -p;
  q.a = (cm1 + root) * p;  // 1 - p = (c + root - 1) / (c + root), no cancellation
  q.sample_time_s = sample_time_s;
  q.cutoff_hz = cutoff_hz;
  return q;
}

sim::StateSpace QFilterToStateSpace(const QFilter& q) {
  Require(std::isfinite(q.a) && std::isfinite(q.b), "QFilter.a/b", q.a, "finite a and b");
  Require(std::isfinite(q.sample_time_s) && q.sample_time_s > 0.0, "QFilter.sample_time_s", q.sample_time_s,
          "sample_time_s > 0");
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Constant(1, 1, -q.b);
  g.B = Eigen::MatrixXd::Constant(1, 1, q.a);
  g.C = Eigen::MatrixXd::Constant(1, 1, 1.0);
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = q.sample_time_s;
  return g;
}

Eigen::VectorXcd QFilterResponse(const QFilter& q, const Eigen::VectorXd& omega) {
  Eigen::VectorXcd out(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    out(i) = q.a / (std::polar(1.0, omega(i) * q.sample_time_s) + q.b);
  }
  return out;
}

int SamplesPerPeriod(double scan_rate_hz, double sample_time_s) {
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "SamplesPerPeriod(sample_time_s)", sample_time_s,
          "sample_time_s > 0");
  Require(std::isfinite(scan_rate_hz) && scan_rate_hz > 0.0, "scan_rate_hz", scan_rate_hz, "scan_rate_hz > 0");
  const double n = 1.0 / (scan_rate_hz * sample_time_s);
  const double nr = std::round(n);
  if (!(nr >= 2.0 && nr < 1e9 && std::abs(n - nr) <= 1e-9 * nr)) {
    throw InputError("Violated constraint: the scan period T_p = 1/scan_rate_hz is a whole number >= 2 of "
                     "samples T_s (N = T_p/T_s)",
                     "scan_rate_hz", fmt::format("{} Hz gives N = {}", scan_rate_hz, n));
  }
  return static_cast<int>(nr);
}

bool LeadsWithinPeriod(int m1, int m2, int samples_per_period) {
  return static_cast<long>(m1) + m2 < samples_per_period;
}

void RequireLeadsWithinPeriod(int m1, int m2, int samples_per_period, const std::string& where,
                              const std::string& context) {
  if (LeadsWithinPeriod(m1, m2, samples_per_period)) return;
  throw InputError("Violated constraint: m1 + m2 < N (causal delay z^(m1+m2-N))", where,
                   fmt::format("m1 + m2 = {}, N = {}{}", static_cast<long>(m1) + m2, samples_per_period, context));
}

void RcOptions::Validate() const {
  Require(std::isfinite(krc) && krc > 0.0, "RcOptions::krc", krc, "krc > 0");
  Require(m1 >= 0, "RcOptions::m1", m1, "m1 >= 0");
  Require(m2 >= 0, "RcOptions::m2", m2, "m2 >= 0");
  Require(std::isfinite(q_cutoff_hz) && q_cutoff_hz > 0.0, "RcOptions::q_cutoff_hz", q_cutoff_hz, "q_cutoff_hz > 0");
}

void RcOptions::ValidateFor(int samples_per_period, double sample_time_s) const {
  Validate();
  Require(samples_per_period >= 2, "samples_per_period", samples_per_period, "N >= 2");
  RequireLeadsWithinPeriod(m1, m2, samples_per_period, "rc.m1");
  Require(std::isfinite(sample_time_s) && sample_time_s > 0.0, "sample_time_s", sample_time_s,
          "sample_time_s > 0");
  Require(q_cutoff_hz < 0.5 / sample_time_s, "rc.q_cutoff_hz", q_cutoff_hz,
          fmt::format("q_cutoff_hz < Nyquist = {} Hz", 0.5 / sample_time_s));
}

RepetitiveController::RepetitiveController()
    : krc_(0.0), qpole_(0.0), qgain_(0.0), len_(1), plug_offset_(1), buf_(1, 0.0) {}

RepetitiveController::RepetitiveController(const RcOptions& rc, int samples_per_period, double sample_time_s) {
  rc.ValidateFor(samples_per_period, sample_time_s);
  q_ = DesignQFilter(rc.q_cutoff_hz, sample_time_s);
  krc_ = rc.krc;
  qpole_ = -q_.b;
  qgain_ = q_.a;
  const int d = samples_per_period - rc.m1;  // D >= m2 + 1 >= 1
  len_ = d + 1;
  plug_offset_ = rc.m2 + 1;
  buf_.assign(len_, 0.0);
  head_ = 0;
}

void RepetitiveController::Reset() {
  std::fill(buf_.begin(), buf_.end(), 0.0);
  head_ = 0;
}

sim::StateSpace RepetitiveToStateSpace(const RcOptions& rc, int samples_per_period, double sample_time_s) {
  rc.ValidateFor(samples_per_period, sample_time_s);
  const QFilter q = DesignQFilter(rc.q_cutoff_hz, sample_time_s);
  const int d = samples_per_period - rc.m1;
  const int n = d + 1;  // x(i) = s[k - i], i = 0..D
  sim::StateSpace g;
  g.A = Eigen::MatrixXd::Zero(n, n);
  g.A(0, 0) = -q.b;
  g.A(0, d) = q.a;
  for (int i = 1; i < n; ++i) g.A(i, i - 1) = 1.0;
  g.B = Eigen::MatrixXd::Zero(n, 1);
  g.B(0, 0) = q.a;
  g.C = Eigen::MatrixXd::Zero(1, n);
  g.C(0, d - rc.m2) = rc.krc;
  g.D = Eigen::MatrixXd::Zero(1, 1);
  g.ts_s = sample_time_s;
  return g;
}

sim::StateSpace PidLoopStateSpace(const sim::StateSpace& plant, const PidOptions& pid) {
  const sim::StateSpace gc = PidToStateSpace(pid);
  RequireDiscreteSisoPlant(plant, pid.sample_time_s, "plant");
  const sim::StateSpace open = sim::Series(gc, plant);
  return sim::Feedback(open, sim::StaticGain(Eigen::MatrixXd::Identity(1, 1), plant.ts_s));
}

sim::StateSpace RcControllerStateSpace(const PidOptions& pid, const RcOptions& rc, int samples_per_period) {
  const sim::StateSpace gc = PidToStateSpace(pid);
  const sim::StateSpace rcb = RepetitiveToStateSpace(rc, samples_per_period, pid.sample_time_s);
  // PID input e + c: Parallel(1, RC) (state x_RC), then G_c.
  const sim::StateSpace plug = sim::Parallel(rcb, sim::StaticGain(Eigen::MatrixXd::Identity(1, 1), gc.ts_s));
  return sim::Series(plug, gc);
}

Eigen::VectorXcd RcControllerResponse(const PidOptions& pid, const RcOptions& rc, int samples_per_period,
                                      const Eigen::VectorXd& omega) {
  const double ts = pid.sample_time_s;
  rc.ValidateFor(samples_per_period, ts);
  const Eigen::VectorXcd gc = sim::FrequencyResponseSiso(PidToStateSpace(pid), omega);  // checks omega
  const Eigen::VectorXcd q = QFilterResponse(DesignQFilter(rc.q_cutoff_hz, ts), omega);
  const double delay = static_cast<double>(samples_per_period - rc.m1);  // D = N - m1
  Eigen::VectorXcd out(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const double wt = omega(i) * ts;
    const sim::Complex h = q(i) * std::polar(1.0, -delay * wt);
    out(i) = gc(i) * (1.0 + rc.krc * std::polar(1.0, rc.m2 * wt) * h / (1.0 - h));
  }
  return out;
}

sim::StateSpace RcLoopStateSpace(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc,
                                 int samples_per_period) {
  pid.Validate();
  RequireDiscreteSisoPlant(plant, pid.sample_time_s, "plant");
  // G_c (1 + RC), then G_p, unit negative feedback.
  const sim::StateSpace open = sim::Series(RcControllerStateSpace(pid, rc, samples_per_period), plant);
  return sim::Feedback(open, sim::StaticGain(Eigen::MatrixXd::Identity(1, 1), plant.ts_s));
}

void RcLoop::Init(const sim::StateSpace& plant_in, const PidOptions& pid) {
  RequireDiscreteSisoPlant(plant_in, pid.sample_time_s, "plant");
  const sim::StateSpace plant =
      plant_in.input_delay_samples > 0 ? sim::AppendDelayStates(plant_in) : plant_in;
  n_ = plant.NumStates();
  A_.resize(static_cast<size_t>(n_) * n_);
  B_.resize(n_);
  C_.resize(n_);
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) A_[static_cast<size_t>(i) * n_ + j] = plant.A(i, j);
    B_[i] = plant.B(i, 0);
    C_[i] = plant.C(0, i);
  }
  // Nonzero span of each row of A and of C: the products outside are exact zeros (the
  // discretised modal plants of the studies are block lower triangular, about half zeros).
  const auto span = [](const double* row, int n) {
    int lo = 0, hi = n;
    while (lo < hi && row[lo] == 0.0) ++lo;
    while (hi > lo && row[hi - 1] == 0.0) --hi;
    return std::pair<int, int>(lo, hi);
  };
  row_span_.resize(n_);
  for (int i = 0; i < n_; ++i) row_span_[i] = span(&A_[static_cast<size_t>(i) * n_], n_);
  c_span_ = span(C_.data(), n_);
  PairRows();
  x_.assign(n_, 0.0);
  xn_.assign(n_, 0.0);
  dp_ = plant.D(0, 0);
  const PidController probe(pid);
  const double loop = 1.0 + dp_ * probe.Feedthrough();
  if (!(std::abs(loop) > 1e-12)) {
    throw InputError("algebraic loop: 1 + D_plant D_pid is 0", "plant.d", ErrorValue(dp_));
  }
  inv_loop_ = 1.0 / loop;
}

RcLoop::RcLoop(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc, int samples_per_period)
    : pid_(pid), has_rc_(true), rc_(rc, samples_per_period, pid.sample_time_s) {
  Init(plant, pid);
}

RcLoop::RcLoop(const sim::StateSpace& plant, const PidOptions& pid) : pid_(pid), has_rc_(false) {
  Init(plant, pid);
}

void RcLoop::PairRows() {
  pairs_.clear();
  single_rows_.clear();
  pair_a_.clear();
  for (int i = 0; i < n_; ++i) {
    if (i + 1 < n_ && row_span_[i] == row_span_[i + 1]) {
      const auto [lo, hi] = row_span_[i];
      pairs_.push_back({i, lo, hi, pair_a_.size()});
      for (int j = lo; j < hi; ++j) {
        pair_a_.push_back(A_[static_cast<size_t>(i) * n_ + j]);
        pair_a_.push_back(A_[static_cast<size_t>(i + 1) * n_ + j]);
      }
      ++i;
    } else {
      single_rows_.push_back(i);
    }
  }
}

namespace {
// Two doubles in one SIMD register (GCC/Clang vector extension; plain scalar code elsewhere).
// Its + and * act on each lane with the rounding of the scalar operation.
typedef double Lanes2 __attribute__((vector_size(16)));
}  // namespace

double RcLoop::Output(double cx, double r) {
  // y = C x + D u with u = Dc (r - y + c) + f (f: the PID's state part) solved for y.
  c_ = has_rc_ ? rc_.Correction() : 0.0;
  double y = cx;
  if (dp_ != 0.0) {
    y = (cx + dp_ * (pid_.Feedthrough() * (r + c_) + pid_.FreeResponse())) * inv_loop_;
  }
  e_ = r - y;
  if (has_rc_) rc_.Step(e_);
  u_ = pid_.Step(e_ + c_);
  return y;
}

double RcLoop::Step(double r) {
  // Zero coefficients are skipped: x is finite (a run stops on divergence), so each skipped
  // product is +-0 and leaves the sums unchanged.
  const double* x = x_.data();
  double cx = 0.0;
  for (int i = c_span_.first; i < c_span_.second; ++i) cx += C_[i] * x[i];
  const double y = Output(cx, r);
  // x[k+1] = A x + B u, row i as acc = B_i u, then acc += A_ij x_j over the row's span in
  // increasing j. Two rows with the same span are summed side by side in the two lanes of one
  // register: each lane does the same operations in the same order as the scalar loop, so the
  // state is the same bit for bit (one dependency chain per pair instead of per row, half the
  // instructions).
  double* xn = xn_.data();
  for (const RowPair& p : pairs_) {
    Lanes2 acc = {B_[p.row] * u_, B_[p.row + 1] * u_};
    const double* w = &pair_a_[p.offset];
#pragma GCC unroll 4
    for (int j = p.lo; j < p.hi; ++j, w += 2) {
      Lanes2 a;
      std::memcpy(&a, w, sizeof a);
      acc += a * x[j];
    }
    xn[p.row] = acc[0];
    xn[p.row + 1] = acc[1];
  }
  for (int i : single_rows_) {
    const double* a = &A_[static_cast<size_t>(i) * n_];
    double acc = B_[i] * u_;
    for (int j = row_span_[i].first; j < row_span_[i].second; ++j) acc += a[j] * x[j];
    xn[i] = acc;
  }
  x_.swap(xn_);
  return y;
}

RcLoopPair::RcLoopPair(RcLoop& a, RcLoop& b) : a_(a), b_(b) {
  if (a.n_ != b.n_ || a.A_ != b.A_ || a.B_ != b.B_ || a.C_ != b.C_ || a.dp_ != b.dp_) {
    throw InputError("the loops of an RcLoopPair have different plants", "RcLoopPair", "plant");
  }
  const int n = a.n_;
  x_.resize(2 * static_cast<size_t>(n));
  xn_.resize(x_.size());
  for (int i = 0; i < n; ++i) {
    x_[2 * i] = a.x_[i];
    x_[2 * i + 1] = b.x_[i];
  }
}

void RcLoopPair::Step(double r, double y[2]) {
  const RcLoop& p = a_;  // the plant's data (the same in b_)
  const auto lanes = [](const double* v) {
    Lanes2 l;
    std::memcpy(&l, v, sizeof l);
    return l;
  };
  const double* x = x_.data();
  Lanes2 cx = {0.0, 0.0};
  for (int i = p.c_span_.first; i < p.c_span_.second; ++i) cx += p.C_[i] * lanes(&x[2 * i]);
  y[0] = a_.Output(cx[0], r);
  y[1] = b_.Output(cx[1], r);
  const Lanes2 u = {a_.u_, b_.u_};
  // RcLoop::Step's row sums, each lane one loop: acc = B_i u, then acc += A_ij x_j in order.
  double* xn = xn_.data();
  for (const RcLoop::RowPair& rp : p.pairs_) {
    Lanes2 acc0 = p.B_[rp.row] * u, acc1 = p.B_[rp.row + 1] * u;
    const double* w = &p.pair_a_[rp.offset];
    for (int j = rp.lo; j < rp.hi; ++j, w += 2) {
      const Lanes2 xj = lanes(&x[2 * j]);
      acc0 += w[0] * xj;
      acc1 += w[1] * xj;
    }
    std::memcpy(&xn[2 * rp.row], &acc0, sizeof acc0);
    std::memcpy(&xn[2 * rp.row + 2], &acc1, sizeof acc1);
  }
  for (int i : p.single_rows_) {
    const double* a = &p.A_[static_cast<size_t>(i) * p.n_];
    Lanes2 acc = p.B_[i] * u;
    for (int j = p.row_span_[i].first; j < p.row_span_[i].second; ++j) acc += a[j] * lanes(&x[2 * j]);
    std::memcpy(&xn[2 * i], &acc, sizeof acc);
  }
  x_.swap(xn_);
}

void RcLoopPair::Release() {
  for (int i = 0; i < a_.n_; ++i) {
    a_.x_[i] = x_[2 * i];
    b_.x_[i] = x_[2 * i + 1];
  }
}

void RcLoop::Reset() {
  std::fill(x_.begin(), x_.end(), 0.0);
  pid_.Reset();
  rc_.Reset();
  e_ = u_ = c_ = 0.0;
}

namespace {
LoopTrajectory RunLoop(RcLoop& loop, const Eigen::VectorXd& r) {
  LoopTrajectory t;
  const Eigen::Index n = r.size();
  t.y.resize(n);
  t.e.resize(n);
  t.u.resize(n);
  t.c.resize(n);
  for (Eigen::Index k = 0; k < n; ++k) {
    if (!std::isfinite(r(k))) throw InputError("non-finite reference sample", fmt::format("r[{}]", k), ErrorValue(r(k)));
    t.y(k) = loop.Step(r(k));
    t.e(k) = loop.LastError();
    t.u(k) = loop.LastControl();
    t.c(k) = loop.LastCorrection();
  }
  return t;
}
}  // namespace

LoopTrajectory SimulateRcLoop(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc,
                              int samples_per_period, const Eigen::VectorXd& r) {
  RcLoop loop(plant, pid, rc, samples_per_period);
  return RunLoop(loop, r);
}

LoopTrajectory SimulatePidLoop(const sim::StateSpace& plant, const PidOptions& pid, const Eigen::VectorXd& r) {
  RcLoop loop(plant, pid);
  return RunLoop(loop, r);
}

}  // namespace spm::design
