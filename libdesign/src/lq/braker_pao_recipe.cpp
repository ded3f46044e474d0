#include "spm/design/lq/braker_pao_recipe.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "conjugate_pairs.h"
#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"

namespace spm::design {

using detail::Complex;
using detail::Fmt;
using detail::LessComplex;
using detail::PairUp;

void PoleRecipeOptions::Validate() const {
  Require(sample_time_s > 0.0 && std::isfinite(sample_time_s), "PoleRecipeOptions::sample_time_s", sample_time_s, "sample_time_s > 0");
  Require(damping > 0.0 && damping < 1.0, "PoleRecipeOptions::damping", damping, "0 < damping < 1");
  Require(slow_frequency_factor > 0.0 && std::isfinite(slow_frequency_factor), "PoleRecipeOptions::slow_frequency_factor",
          slow_frequency_factor, "slow_frequency_factor > 0");
  Require(num_slow_pairs >= 0, "PoleRecipeOptions::num_slow_pairs", num_slow_pairs, "num_slow_pairs >= 0");
  Require(delay_radius >= 0.0 && delay_radius < 1.0, "PoleRecipeOptions::delay_radius", delay_radius, "0 <= delay_radius < 1");
  Require(num_delay_on_circle >= 0, "PoleRecipeOptions::num_delay_on_circle", num_delay_on_circle, "num_delay_on_circle >= 0");
  Require(std::isfinite(delay_phase_rad), "PoleRecipeOptions::delay_phase_rad", delay_phase_rad, "finite");
  Require(real_tol > 0.0 && real_tol <= 1e-3, "PoleRecipeOptions::real_tol", real_tol, "0 < real_tol <= 1e-3");
}

std::vector<RecipePole> BrakerPaoPoleRecipe(const sim::ComplexVector& plant_poles, const sim::ComplexVector& plant_zeros,
                                            int delay_samples, const PoleRecipeOptions& options) {
  options.Validate();
  Require(delay_samples >= 0, "BrakerPaoPoleRecipe(delay_samples)", delay_samples, "delay_samples >= 0");
  Require(options.num_delay_on_circle <= delay_samples, "PoleRecipeOptions::num_delay_on_circle",
          options.num_delay_on_circle, "num_delay_on_circle <= delay samples");
  const double ts = options.sample_time_s;
  const auto blocks = PairUp(plant_poles, options.real_tol, "BrakerPaoPoleRecipe(plant_poles)");
  std::vector<RecipePole> out;
  // Complex pairs: natural frequency and damping of s = ln(z) / ts.
  struct Pair { Complex z; double wn; };
  std::vector<Pair> pairs;
  std::vector<double> reals;
  for (const auto& b : blocks) {
    if (b.pair) {
      if (std::abs(b.lambda) >= 1.0 || std::abs(b.lambda) == 0.0) {
        throw InputError("complex plant pole outside the open unit disc (no damping defined)",
                         "BrakerPaoPoleRecipe(plant_poles)", Fmt(b.lambda));
      }
      pairs.push_back({b.lambda, std::abs(std::log(b.lambda)) / ts});
    } else {
      reals.push_back(b.lambda.real());
    }
  }
  std::vector<size_t> order(pairs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return pairs[a].wn < pairs[b].wn; });
  const double zeta = options.damping, wd = std::sqrt(1.0 - zeta * zeta);
  for (size_t r = 0; r < order.size(); ++r) {
    const Pair& p = pairs[order[r]];
    const bool slow = static_cast<int>(r) < options.num_slow_pairs;
    const double wn = p.wn * (slow ? options.slow_frequency_factor : 1.0);
    const Complex s(-zeta * wn, wn * wd);
    const Complex z = std::exp(s * ts);
    const std::string rule = slow ? "damped_slow_x" : "damped";
    out.push_back({p.z, z, rule});
    out.push_back({std::conj(p.z), std::conj(z), rule});
  }
  // Real poles of G_3: the integrator (z = 1) first, then the plant's.
  std::vector<double> g3_reals = {1.0};
  g3_reals.insert(g3_reals.end(), reals.begin(), reals.end());
  auto slowness = [](double z) { return z <= 0.0 ? 1e300 : std::abs(std::log(std::abs(z))); };
  size_t slowest = 0;
  for (size_t i = 1; i < g3_reals.size(); ++i) {
    if (slowness(g3_reals[i]) < slowness(g3_reals[slowest])) slowest = i;
  }
  for (size_t i = 0; i < g3_reals.size(); ++i) {
    const double z = g3_reals[i];
    if (i == slowest && options.cancel_slowest_real_pole) {
      double best = 0.0, dist = 1e300;
      bool found = false;
      for (const auto& q : plant_zeros) {
        if (std::abs(q.imag()) > options.real_tol * std::max(1.0, std::abs(q)) || std::abs(q.real()) >= 1.0) continue;
        if (std::abs(q.real() - z) < dist) {
          dist = std::abs(q.real() - z);
          best = q.real();
          found = true;
        }
      }
      if (found) {
        out.push_back({Complex(z, 0.0), Complex(best, 0.0), "cancel_zero"});
        continue;
      }
    }
    out.push_back({Complex(z, 0.0), Complex(z, 0.0), "kept_real"});
  }
  for (int k = 0; k < delay_samples; ++k) {
    if (k < options.num_delay_on_circle) {
      const double ang = options.delay_phase_rad + 2.0 * std::numbers::pi * k / options.num_delay_on_circle;
      Complex z = std::polar(options.delay_radius, ang);
      if (std::abs(z.imag()) < 1e-15) z.imag(0.0);
      out.push_back({Complex(0.0, 0.0), z, "delay_circle"});
    } else {
      out.push_back({Complex(0.0, 0.0), Complex(0.0, 0.0), "delay_origin"});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const RecipePole& a, const RecipePole& b) { return LessComplex(a.closed_loop, b.closed_loop); });
  return out;
}

sim::ComplexVector RecipePoles(const std::vector<RecipePole>& recipe) {
  sim::ComplexVector p;
  for (const auto& r : recipe) p.push_back(r.closed_loop);
  return p;
}

std::vector<RecipePole> BrakerPaoPoleRecipe(const sim::StateSpace& g1, const PoleRecipeOptions& options) {
  sim::Validate(g1, "BrakerPaoPoleRecipe(G_1)");
  Require(g1.IsDiscrete(), "BrakerPaoPoleRecipe(G_1)", g1.ts_s, "discrete model");
  Require(g1.NumInputs() == 1 && g1.NumOutputs() == 1, "BrakerPaoPoleRecipe(G_1)", g1.NumInputs(), "SISO model");
  // sim::TransmissionZeros detects relative degrees with a Markov-parameter threshold relative to
  // ||B||; ZOH models of high continuous relative degree have tiny but nonzero C A^k B and may be
  // reported "identically zero". The QZ path on the Rosenbrock pencil is used then.
  sim::ComplexVector zeros;
  try {
    zeros = sim::TransmissionZeros(g1);
  } catch (const InputError&) {
    zeros = sim::TransmissionZerosQz(g1);
  }
  return BrakerPaoPoleRecipe(sim::Poles(g1), zeros, g1.input_delay_samples, options);
}

sim::ComplexVector LqrRecipePoles(const sim::StateSpace& g1, const PoleRecipeOptions& options) {
  sim::StateSpace no_delay = g1;
  no_delay.input_delay_samples = 0;
  PoleRecipeOptions o = options;
  o.num_delay_on_circle = 0;
  std::vector<RecipePole> recipe = BrakerPaoPoleRecipe(no_delay, o);
  // The integrator of G_3 (open loop z = 1) is not part of G_1: drop it and give its target (the
  // zero, when it was cancelled) to the slowest real plant pole.
  auto integ = std::find_if(recipe.begin(), recipe.end(), [](const RecipePole& p) {
    return p.open_loop == sim::Complex(1.0, 0.0) && (p.rule == "cancel_zero" || p.rule == "kept_real");
  });
  assert(integ != recipe.end());
  const RecipePole dropped = *integ;
  recipe.erase(integ);
  if (dropped.rule == "cancel_zero") {
    RecipePole* slowest = nullptr;
    for (auto& p : recipe) {
      if (p.rule != "kept_real" || p.open_loop.real() <= 0.0) continue;
      if (!slowest || std::abs(std::log(p.open_loop.real())) < std::abs(std::log(slowest->open_loop.real()))) {
        slowest = &p;
      }
    }
    if (slowest) slowest->closed_loop = dropped.closed_loop;
  }
  return RecipePoles(recipe);
}

}  // namespace spm::design
