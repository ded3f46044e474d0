#include "spm/design/repetitive/rc_sweep.h"

#include "spm/sim/parallel.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <thread>

#include "rc_lazy_table.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"
#include "spm/sim/parallel.h"

namespace spm::design {

namespace {

// |Q(e^{j omega T_s})| on omega (as QFilterResponse, then the modulus).
Eigen::VectorXd QMagnitude(const QFilter& q, const Eigen::VectorXd& omega) {
  return QFilterResponse(q, omega).cwiseAbs();
}

// e^{j m2 omega T_s} on omega.
Eigen::VectorXcd LeadResponse(int m2, const Eigen::VectorXd& omega, double ts) {
  Eigen::VectorXcd lead(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) lead(i) = std::polar(1.0, m2 * omega(i) * ts);
  return lead;
}

// min_i 1 - |Q_i| |1 - k_rc lead_i T_i| (the small-gain margin of (5) on the grid), the value
// of the plain loop over i with std::abs. Found without a hypot per frequency: the squares
// v_i = |Q_i|^2 |1 - k_rc lead_i T_i|^2 are within a few ulp of t_i^2, t_i = |Q_i| |...|, so
// the largest t_i has v_i >= (1 - kCandidateRelTol) max v; only those candidates get the exact
// expression, and 1 - t is non-increasing in t, so their minimum is the plain loop's, bit for
// bit. Non-finite or extreme squares: the plain loop.
double MinSmallGainMargin(const Eigen::VectorXd& q_abs, const Eigen::VectorXcd& lead, const Eigen::VectorXcd& t,
                          double krc) {
  constexpr double kCandidateRelTol = 1e-12;  // >> the ~8 ulp between v_i and t_i^2
  constexpr double kTinySquare = 1e-290, kHugeSquare = 1e290;
  const Eigen::Index n = t.size();
  auto factor = [&](Eigen::Index i) { return 1.0 - krc * lead(i) * t(i); };
  auto exact = [&](Eigen::Index i) { return 1.0 - q_abs(i) * std::abs(factor(i)); };
  double v_max = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i) v_max = std::max(v_max, q_abs(i) * q_abs(i) * std::norm(factor(i)));
  double m = std::numeric_limits<double>::infinity();
  const bool squares_ok = v_max > kTinySquare && v_max < kHugeSquare;
  const double threshold = (1.0 - kCandidateRelTol) * v_max;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (squares_ok && !(q_abs(i) * q_abs(i) * std::norm(factor(i)) >= threshold)) continue;
    m = std::min(m, exact(i));
  }
  return m;
}

// Cap of each table map, in grid values (8 or 16 bytes each).
constexpr long kMaxMarginTableValues = 1L << 21;

}  // namespace

struct RcMarginTables {
  Eigen::VectorXd omega;  // the context's grid
  double ts = 0.0;
  detail::LazyTableMap<std::pair<double, double>, Eigen::VectorXd> q_magnitude{kMaxMarginTableValues};  // by (a, b)
  detail::LazyTableMap<int, Eigen::VectorXcd> lead{kMaxMarginTableValues};                              // by m2

  // Tables for q and m2, each nullptr when over the cap.
  std::shared_ptr<const Eigen::VectorXd> Q(const QFilter& q) {
    return q_magnitude.Get({q.a, q.b}, omega.size(), [&] { return QMagnitude(q, omega); });
  }
  std::shared_ptr<const Eigen::VectorXcd> Lead(int m2) {
    return lead.Get(m2, omega.size(), [&] { return LeadResponse(m2, omega, ts); });
  }
};

void RcSweepOptions::Validate() const {
  Require(error_periods >= 1, "RcSweepOptions::error_periods", error_periods, "error_periods >= 1");
  Require(threads >= 0, "RcSweepOptions::threads", threads, "threads >= 0");
  Require(std::isfinite(divergence_factor) && divergence_factor > 1.0, "RcSweepOptions::divergence_factor", divergence_factor,
          "divergence_factor > 1");
}

namespace {

// The measurements of RunSweepPoint, one output sample after the other.
class SweepMeasure {
 public:
  SweepMeasure(const Eigen::VectorXd& r, int samples_per_period, int error_periods, double divergence_factor)
      : n_(r.size()), nper_(samples_per_period),
        win_begin_(n_ - static_cast<long>(error_periods) * samples_per_period),
        limit_(divergence_factor * std::max(r.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min())) {
    res_.cycle_max_abs_error = Eigen::VectorXd::Constant(n_ / nper_, std::numeric_limits<double>::infinity());
  }

  // Takes y[k] for r[k]; false (and diverged) when |y| exceeds the limit: the run stops there.
  bool Add(long k, double rk, double y) {
    if (!(std::abs(y) <= limit_)) {
      res_.diverged = true;
      return false;
    }
    const double e = std::abs(rk - y);
    cyc_ = std::max(cyc_, e);
    if ((k + 1) % nper_ == 0) {
      res_.cycle_max_abs_error((k + 1) / nper_ - 1) = cyc_;
      cyc_ = 0.0;
    }
    if (k >= win_begin_) {
      emax_ = std::max(emax_, e);
      esq_ += e * e;
      ymax_ = std::max(ymax_, y);
      ymin_ = std::min(ymin_, y);
    }
    return true;
  }

  RcSweepResult Result() const {
    RcSweepResult res = res_;
    const double inf = std::numeric_limits<double>::infinity();
    if (res.diverged) {
      res.e_max_pct = res.e_rms_pct = res.max_abs_error = res.rms_error = inf;
      return res;
    }
    const double range = ymax_ - ymin_;
    res.max_abs_error = emax_;
    res.rms_error = std::sqrt(esq_ / static_cast<double>(n_ - win_begin_));
    res.e_max_pct = 100.0 * emax_ / range;
    res.e_rms_pct = 100.0 * res.rms_error / range;
    return res;
  }

 private:
  long n_, nper_, win_begin_;
  double limit_;
  RcSweepResult res_;
  double ymax_ = -std::numeric_limits<double>::infinity(), ymin_ = std::numeric_limits<double>::infinity();
  double emax_ = 0.0, esq_ = 0.0, cyc_ = 0.0;
};

// Steps loop alone from sample k on until the end of r or its divergence.
void RunAloneFrom(long k, RcLoop& loop, const Eigen::VectorXd& r, SweepMeasure& m) {
  for (; k < r.size(); ++k) {
    if (!m.Add(k, r(k), loop.Step(r(k)))) return;
  }
}

}  // namespace

RcSweepResult RunSweepPoint(RcLoop& loop, const Eigen::VectorXd& r, int samples_per_period, int error_periods,
                            double divergence_factor) {
  loop.Reset();
  SweepMeasure m(r, samples_per_period, error_periods, divergence_factor);
  RunAloneFrom(0, loop, r, m);
  return m.Result();
}

std::array<RcSweepResult, 2> RunSweepPointPair(RcLoop& a, RcLoop& b, const Eigen::VectorXd& r, int samples_per_period,
                                               int error_periods, double divergence_factor) {
  a.Reset();
  b.Reset();
  SweepMeasure ma(r, samples_per_period, error_periods, divergence_factor);
  SweepMeasure mb = ma;
  RcLoopPair pair(a, b);
  bool a_on = true, b_on = true;
  long k = 0;
  double y[2];
  for (; k < r.size() && a_on && b_on; ++k) {
    pair.Step(r(k), y);
    a_on = ma.Add(k, r(k), y[0]);
    b_on = mb.Add(k, r(k), y[1]);
  }
  pair.Release();  // the one still running goes on alone
  if (a_on) RunAloneFrom(k, a, r, ma);
  if (b_on) RunAloneFrom(k, b, r, mb);
  return {ma.Result(), mb.Result()};
}

std::vector<RcSweepResult> SweepRcLoops(const sim::StateSpace& plant, const PidOptions& pid, const Eigen::VectorXd& r,
                                        int samples_per_period, const std::vector<RcOptions>& points,
                                        const RcSweepOptions& options,
                                        const std::function<void(long, long)>& progress) {
  options.Validate();
  pid.Validate();
  for (size_t i = 0; i < points.size(); ++i) {
    try {
      points[i].ValidateFor(samples_per_period, pid.sample_time_s);
    } catch (const InputError& e) {
      throw e.WithWhere(fmt::format("points[{}].{}", i, e.Where()));
    }
  }
  Require(r.size() >= static_cast<long>(options.error_periods) * samples_per_period, "SweepRcLoops(r)", r.size(),
          "at least error_periods N samples");
  for (Eigen::Index k = 0; k < r.size(); ++k) {
    if (!std::isfinite(r(k))) throw InputError("non-finite reference sample", fmt::format("r[{}]", k), ErrorValue(r(k)));
  }
  if (!points.empty()) RcLoop probe(plant, pid, points[0], samples_per_period);  // plant checks

  const long total = static_cast<long>(points.size());
  std::vector<RcSweepResult> results(points.size());
  std::atomic<long> done{0};
  std::mutex progress_mutex;
  const long report_every = std::max<long>(1, total / 100);
  sim::ParallelFor(total, options.threads, [&](long i) {
    RcLoop loop(plant, pid, points[static_cast<size_t>(i)], samples_per_period);
    results[static_cast<size_t>(i)] =
        RunSweepPoint(loop, r, samples_per_period, options.error_periods, options.divergence_factor);
    const long d = done.fetch_add(1) + 1;
    if (progress && (d % report_every == 0 || d == total)) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      progress(d, total);
    }
  });
  return results;
}

int CyclesToConverge(const Eigen::VectorXd& c, double tolerance) {
  Require(std::isfinite(tolerance) && tolerance > 0.0, "CyclesToConverge tolerance", tolerance, "tolerance > 0");
  if (c.size() == 0 || !std::isfinite(c(c.size() - 1))) return -1;
  const double limit = (1.0 + tolerance) * c(c.size() - 1);
  int cycles = 0;
  for (Eigen::Index k = 0; k < c.size(); ++k) {
    if (!(c(k) <= limit)) cycles = static_cast<int>(k) + 1;
  }
  return cycles;
}

RcGridContext MakeRcGridContext(const sim::StateSpace& plant, const PidOptions& pid, int grid_points,
                                const RcStabilityOptions& stability, int error_periods, double divergence_factor,
                                double converge_tolerance) {
  stability.Validate();
  Require(error_periods >= 1, "RcGridContext error_periods", error_periods, "error_periods >= 1");
  Require(std::isfinite(divergence_factor) && divergence_factor > 1.0, "RcGridContext divergence_factor",
          divergence_factor, "divergence_factor > 1");
  Require(std::isfinite(converge_tolerance) && converge_tolerance > 0.0, "RcGridContext converge_tolerance",
          converge_tolerance, "converge_tolerance > 0");
  RcGridContext c;
  c.plant = plant;
  c.pid = pid;
  c.T = PidLoopStateSpace(plant, pid);
  c.omega = NyquistGrid(pid.sample_time_s, grid_points);
  c.T_response = sim::FrequencyResponseSiso(c.T, c.omega);
  c.stability_cache = RcStabilityCache(c.T);
  c.margin_tables = std::make_shared<RcMarginTables>();
  c.margin_tables->omega = c.omega;
  c.margin_tables->ts = pid.sample_time_s;
  c.stability = stability;
  c.error_periods = error_periods;
  c.divergence_factor = divergence_factor;
  c.converge_tolerance = converge_tolerance;
  return c;
}

namespace {

// EvaluateRcGridPoint without the simulation (and its cycles_to_converge).
RcGridPointResult AnalyseRcGridPoint(const RcGridContext& ctx, const RcOptions& rc, int samples_per_period,
                                     const Eigen::VectorXd& r) {
  const double ts = ctx.pid.sample_time_s;
  const RcParameters par = MakeRcParameters(rc, samples_per_period, ts);
  Require(r.size() >= static_cast<Eigen::Index>(ctx.error_periods) * samples_per_period, "EvaluateRcGridPoint r",
          r.size(), "at least error_periods N samples");
  RcGridPointResult out;
  out.stability = ctx.stability_cache.Valid() ? ExactStability(ctx.stability_cache, par, ctx.stability)
                                              : ExactStability(ctx.T, par, ctx.stability);
  std::shared_ptr<const Eigen::VectorXd> q_abs;
  std::shared_ptr<const Eigen::VectorXcd> lead;
  if (ctx.margin_tables) {
    q_abs = ctx.margin_tables->Q(par.q);
    lead = ctx.margin_tables->Lead(par.m2);
  }
  if (!q_abs) q_abs = std::make_shared<const Eigen::VectorXd>(QMagnitude(par.q, ctx.omega));
  if (!lead) lead = std::make_shared<const Eigen::VectorXcd>(LeadResponse(par.m2, ctx.omega, ts));
  out.small_gain_margin = MinSmallGainMargin(*q_abs, *lead, ctx.T_response, par.krc);
  return out;
}

// Stores the simulation and its cycles_to_converge into out.
void SetSimulation(const RcGridContext& ctx, RcSweepResult sim, RcGridPointResult& out) {
  out.simulation = std::move(sim);
  out.cycles_to_converge =
      out.simulation.diverged ? -1 : CyclesToConverge(out.simulation.cycle_max_abs_error, ctx.converge_tolerance);
}

}  // namespace

RcGridPointResult EvaluateRcGridPoint(const RcGridContext& ctx, const RcOptions& rc, int samples_per_period,
                                      const Eigen::VectorXd& r) {
  RcGridPointResult out = AnalyseRcGridPoint(ctx, rc, samples_per_period, r);
  RcLoop loop(ctx.plant, ctx.pid, rc, samples_per_period);
  SetSimulation(ctx, RunSweepPoint(loop, r, samples_per_period, ctx.error_periods, ctx.divergence_factor), out);
  return out;
}

std::array<RcGridPointResult, 2> EvaluateRcGridPointPair(const RcGridContext& ctx, const RcOptions& a,
                                                         const RcOptions& b, int samples_per_period,
                                                         const Eigen::VectorXd& r) {
  std::array<RcGridPointResult, 2> out = {AnalyseRcGridPoint(ctx, a, samples_per_period, r),
                                          AnalyseRcGridPoint(ctx, b, samples_per_period, r)};
  RcLoop loop_a(ctx.plant, ctx.pid, a, samples_per_period);
  RcLoop loop_b(ctx.plant, ctx.pid, b, samples_per_period);
  std::array<RcSweepResult, 2> sims =
      RunSweepPointPair(loop_a, loop_b, r, samples_per_period, ctx.error_periods, ctx.divergence_factor);
  SetSimulation(ctx, std::move(sims[0]), out[0]);
  SetSimulation(ctx, std::move(sims[1]), out[1]);
  return out;
}

M1Choice ChooseM1(const std::vector<RcSweepResult>& results_by_m1) {
  M1Choice choice;
  for (const auto& x : results_by_m1) choice.worst_e_max_pct = std::max(choice.worst_e_max_pct, x.diverged ? 0.0 : x.e_max_pct);
  for (size_t i = 0; i < results_by_m1.size(); ++i) {
    const RcSweepResult& x = results_by_m1[i];
    choice.e_max_normalized.push_back(choice.worst_e_max_pct > 0.0 ? x.e_max_pct / choice.worst_e_max_pct
                                                                   : std::numeric_limits<double>::quiet_NaN());
    if (!x.diverged &&
        (choice.best_m1 < 0 || x.e_max_pct < results_by_m1[static_cast<size_t>(choice.best_m1)].e_max_pct)) {
      choice.best_m1 = static_cast<int>(i);
    }
  }
  return choice;
}

long BestStableGridPoint(const std::vector<GridPointOutcome>& points) {
  long best = -1;
  double best_e = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < points.size(); ++i) {
    const GridPointOutcome& p = points[i];
    if (p.exact_stable && !p.diverged && p.e_max_pct < best_e) {
      best_e = p.e_max_pct;
      best = static_cast<long>(i);
    }
  }
  return best;
}

}  // namespace spm::design
