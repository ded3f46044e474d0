#pragma once
// The pole recipe of Braker & Pao Sec. III-B (requested closed-loop poles of the delay- and
// integrator-augmented G_3 in the z-plane) and its LQR-type variant on G_1 alone (Sec. V, Fig. 7).
// The poles are placed by PlacePoles (pole_placement.h).
#include <string>
#include <vector>

#include "spm/sim/state_space.h"

namespace spm::design {

/// Options of the pole recipe of Braker & Pao Sec. III-B (z-plane, sample time ts_s).
struct PoleRecipeOptions {
  double sample_time_s = 4e-5;        ///< ts (s), 25 kHz in the paper; > 0
  double damping = 0.7;               ///< zeta assigned to every complex plant pole; (0, 1)
  double slow_frequency_factor = 1.16;///< natural-frequency factor of the slowest complex pairs; > 0
  /// Number of slowest complex pairs whose natural frequency is multiplied (the paper: "the
  /// natural frequency of the slowest two"; read as two pairs); >= 0.
  int num_slow_pairs = 2;
  double delay_radius = 0.5;          ///< radius r of the delay-pole circle; [0, 1)
  int num_delay_on_circle = 8;        ///< delay poles placed on the circle (rest at z = 0); >= 0
  double delay_phase_rad = 0.0;       ///< angle of the first circle pole; poles at phase + 2 pi k / count
  /// Move the slowest real pole of G_3 (the integrator pole at z = 1 unless the plant has a slower
  /// real pole) onto the nearest stable real transmission zero of G_1.
  bool cancel_slowest_real_pole = true;
  double real_tol = 1e-9;             ///< a pole/zero is real when |Im| <= real_tol max(1, |z|); (0, 1e-3]

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("sample_time_s", sample_time_s, "s", "sample time of the z-plane design; > 0");
    v("damping", damping, "", "damping ratio assigned to every complex plant pole; (0, 1)");
    v("slow_frequency_factor", slow_frequency_factor, "", "natural-frequency factor of the slowest complex pairs; > 0");
    v("num_slow_pairs", num_slow_pairs, "", "number of slowest complex pairs whose natural frequency is scaled; >= 0");
    v("delay_radius", delay_radius, "", "radius of the circle the delay poles are placed on; [0, 1)");
    v("num_delay_on_circle", num_delay_on_circle, "", "delay poles placed on the circle, the rest at z = 0; >= 0");
    v("delay_phase_rad", delay_phase_rad, "rad", "angle of the first delay pole on the circle");
    v("cancel_slowest_real_pole", cancel_slowest_real_pole, "", "move the slowest real pole onto its neighbouring zero");
    v("real_tol", real_tol, "", "relative imaginary-part tolerance below which a pole or zero is real");
  }
};

/// What the recipe did to one pole.
struct RecipePole {
  sim::Complex open_loop;   ///< open-loop pole of G_3 (z)
  sim::Complex closed_loop; ///< requested closed-loop pole (z)
  std::string rule;         ///< "damped", "damped_slow_x", "kept_real", "cancel_zero", "delay_circle", "delay_origin"
};

/// Requested closed-loop poles of G_3 (Braker & Pao Sec. III-B), in the z-plane at ts:
///  - every complex plant pole z = exp(s ts): s -> w_n (-zeta +- j sqrt(1 - zeta^2)), w_n = |s|
///    kept, except the num_slow_pairs pairs with the smallest w_n, whose w_n is multiplied by
///    slow_frequency_factor;
///  - the slowest real pole of G_3 ({1 (integrator)} and the real plant poles, slowest = smallest
///    |ln |z||) onto the nearest real zero of G_1 inside the unit circle (if cancel_slowest_real_pole
///    and such a zero exists; otherwise kept); the other real plant poles kept;
///  - the delay_samples delay poles (z = 0): num_delay_on_circle at delay_radius e^{j(phase + 2 pi k / count)},
///    the rest at z = 0.
/// Inputs: plant_poles = eig(A) of G_1 (n_s), plant_zeros = transmission zeros of G_1, the number
/// of delay samples n_d. Returns 1 + n_s + n_d poles (sorted by (real, imag)) with the rule per pole.
/// Throws InputError (options, num_delay_on_circle > delay_samples, a plant pole at z = 0 or
/// |z| >= 1 when complex: ln undefined / no damping, unpaired complex poles).
std::vector<RecipePole> BrakerPaoPoleRecipe(const sim::ComplexVector& plant_poles,
                                            const sim::ComplexVector& plant_zeros, int delay_samples,
                                            const PoleRecipeOptions& options = {});

/// The requested poles of BrakerPaoPoleRecipe as a list.
sim::ComplexVector RecipePoles(const std::vector<RecipePole>& recipe);

/// The recipe for a discrete G_1 with its input delay (sim::Poles, sim::TransmissionZeros,
/// n_d = g1.input_delay_samples). Throws InputError (continuous or non-SISO model, and as above).
std::vector<RecipePole> BrakerPaoPoleRecipe(const sim::StateSpace& g1, const PoleRecipeOptions& options = {});

/// Poles for an LQR-type gain on G_1 alone (no integrator, no delay) from the III-B recipe
/// (Sec. V, Fig. 7): complex poles as in BrakerPaoPoleRecipe, the slowest real plant pole onto
/// the nearest stable real zero of G_1, other real poles kept. n_s values, sorted.
/// Throws InputError as BrakerPaoPoleRecipe.
sim::ComplexVector LqrRecipePoles(const sim::StateSpace& g1, const PoleRecipeOptions& options);

}  // namespace spm::design
