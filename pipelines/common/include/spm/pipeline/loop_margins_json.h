#pragma once
// Loop margins as results.json lays them out (issue 15 part 5): one row per feedback loop, its
// margins (sim::LoopMargins) on the design model and, when given, on the measured FRF points the
// model was identified from, with the flag `measured_disagrees`. The numbers are libsim's
// (loop_margins.h); this lays them out, for spm-lqr and spm-rc alike.
#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "spm/pipeline/json_io.h"
#include "spm/sim/errors.h"
#include "spm/sim/loop_margins.h"
#include "spm/sim/state_space.h"

namespace spm::pipeline {

/// [margins]: the frequency grid of the margins on a model and the peak of |S| that flags a loop.
struct LoopMarginsOptions {
  double min_hz = 1.0;                     ///< lowest frequency of the model grid (Hz); > 0, below Nyquist
  int grid_points = 4000;                  ///< log-spaced points min_hz..Nyquist; >= 10
  double peak_sensitivity_limit_db = 6.0;  ///< |S| peak above which a loop is flagged (dB; 6 dB = |S| 2)

  template <class V>
  void VisitFields(V&& v) {
    v("min_hz", min_hz, "Hz", "lowest frequency of the margin grid; > 0, below Nyquist");
    v("grid_points", grid_points, "", "log-spaced points of the margin grid; >= 10");
    v("peak_sensitivity_limit_db", peak_sensitivity_limit_db, "dB", "peak of |S| above which a loop is flagged");
  }
  void Validate() const {
    Require(std::isfinite(min_hz) && min_hz > 0.0, "LoopMarginsOptions::min_hz", min_hz, "min_hz > 0");
    Require(grid_points >= 10, "LoopMarginsOptions::grid_points", grid_points, "grid_points >= 10");
    Require(std::isfinite(peak_sensitivity_limit_db), "LoopMarginsOptions::peak_sensitivity_limit_db",
            peak_sensitivity_limit_db, "finite");
  }
};

/// Measured plant FRF points (Hz, complex response), e.g. an experiment's estimate or a CSV.
struct MeasuredFrfPoints {
  Eigen::VectorXd freq_hz;
  Eigen::VectorXcd response;
};

/// The points with 0 < f <= Nyquist (0.5 / sample_time_s), order kept. Throws InputError with
/// `where` when fewer than 2 remain.
MeasuredFrfPoints PointsBelowNyquist(const Eigen::VectorXd& freq_hz, const Eigen::VectorXcd& response,
                                     double sample_time_s, const std::string& where);

/// The model grid: options.grid_points log-spaced from options.min_hz to the Nyquist 0.5 /
/// sample_time_s. Throws InputError with `where` (the stage's key of margins.min_hz) when min_hz is
/// not below Nyquist.
Eigen::VectorXd LoopMarginsGrid(const LoopMarginsOptions& options, double sample_time_s, const std::string& where);

/// {gain_margin_db, phase_crossover_hz, phase_margin_deg, gain_crossover_hz, delay_margin_s (null
/// where there is no crossing), peak_sensitivity_db, peak_sensitivity_hz, gain_crossovers,
/// phase_crossovers, excluded_points, violated (sim::MarginsViolated with peak_limit_db)}.
Json LoopMarginsJson(const sim::LoopMargins& margins, double peak_limit_db);

/// One loop L = controller x plant (negative unit feedback, SISO, discrete or continuous alike):
/// {loop: name, model: margins of L(f) = plant(f) controller(f) on grid_hz
/// (sim::LoopMarginsOfResponse, each factor the response of its own realization), and with
/// `measured`: measured: margins of the points measured.response(f) x controller(f)
/// (LoopMarginsFromPoints); model_winding_turns, measured_winding_turns: turns of 1 + L about
/// the origin over the measured frequencies on the model and on the points
/// (sim::WindingAboutMinusOne); measured_disagrees: the margins fine on the model and violated on
/// the points, or the turns differing by more than half a turn (the measured loop then has
/// another number of unstable closed-loop poles than the model's, by the Nyquist criterion)},
/// kind derived. The product of the two responses, not the response of sim::Series(plant,
/// controller): a realization of the series connection mixes the two state scalings, and for a
/// badly scaled plant (the afm_rc surrogate's ZPK realization: |C| ~ 1e18, |B| ~ 0.04) its
/// Hessenberg solve loses every digit (issue 17: the PID loop's L at 3 Hz came out -0.18
/// instead of 0.05 - 23.8j). Throws what sim:: throws (sizes, sample times).
Json LoopMarginsRow(const std::string& name, const sim::StateSpace& controller, const sim::StateSpace& plant,
                    const Eigen::VectorXd& grid_hz, const MeasuredFrfPoints* measured, double peak_limit_db);

/// The same row for a controller given by its frequency response (Hz -> complex, e.g. a closed
/// form of a repetitive controller whose realization has N states): the model loop is
/// plant(f) x controller(f) (sim::LoopMarginsOfResponse, each crossing refined on that product),
/// the measured loop measured.response(f) x controller(f). The state-space overload is this with
/// controller(f) = FrequencyResponseSiso(controller, 2 pi f). Throws InputError (plant not a valid
/// SISO model, a response of the wrong size) and what sim:: throws.
Json LoopMarginsRow(const std::string& name, const sim::LoopResponse& controller, const sim::StateSpace& plant,
                    const Eigen::VectorXd& grid_hz, const MeasuredFrfPoints* measured, double peak_limit_db);

}  // namespace spm::pipeline
