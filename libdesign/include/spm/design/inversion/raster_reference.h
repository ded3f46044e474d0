#pragma once
// Desired trajectories of the STM raster scan (Zou & Devasia Fig. 2) and the exact first-order-
// hold integration used for the bounded (noncausal) inverse inputs of eq. (19).
//
// Smoothness (Lemma 5): with the weights of eq. (28) G_opt is proper (relative degree 2: G_rq(j inf)
// = r(inf) = rho (80/4)^2 > 0), so y^_d = y_d and Lemma 6 only needs y_d bounded: the piecewise-
// linear raster itself is used, no derivative of y_d is formed.
//
// Hold: every signal here is piecewise linear between its samples (first-order hold) with all
// breakpoints on the sample grid, so the FOH discretization below is exact for it (no
// discretization error, only rounding), both forward and backward in time.
#include <Eigen/Dense>

#include "spm/sim/state_space.h"

namespace spm::design {

/// Raster-scan options (section "trajectory"). Time unit ms (the models use rad/ms).
struct TrajectoryOptions {
  double scan_rate_hz = 250.0;        ///< s_r: x periods (forward + return) per second; > 0
  double scan_size_angstrom = 30.0;   ///< L: the image is L x L, x and y span [-L/2, L/2]; > 0
  int lines = 8;                      ///< scan lines per frame (the y staircase period); >= 2
  int samples_per_period = 4000;      ///< samples per x period 1/s_r (sample time h = 1/(s_r N)); >= 8
  double forward_fraction = 0.5;      ///< share of the x period on the forward (imaging) stroke; (0, 1)

  void Validate() const;

  template <class V>
  void VisitFields(V&& v) {
    v("scan_rate_hz", scan_rate_hz, "Hz", "scan rate s_r = 1/T_s (Fig. 2(c)); > 0");
    v("scan_size_angstrom", scan_size_angstrom, "angstrom", "scan size L of the L x L image; > 0");
    v("lines", lines, "", "scan lines per frame: y steps once per return stroke; >= 2");
    v("samples_per_period", samples_per_period, "", "samples per x period; >= 8");
    v("forward_fraction", forward_fraction, "", "fraction of the x period on the forward stroke; (0, 1)");
  }
};

/// A scalar signal sampled at t_k = k h_ms, k = 0..N-1, linear between samples.
/// periodic: the signal has period N h (sample N equals sample 0);
/// otherwise it is constant (values(0) before t_0, values(N-1) after t_{N-1}).
struct SampledSignal {
  double h_ms = 0.0;
  Eigen::VectorXd values;
  bool periodic = true;

  int Size() const { return static_cast<int>(values.size()); }
  double DurationMs() const { return h_ms * Size(); }
};

/// Sample times t_k = k h_ms, k = 0..N-1, of a sampled signal (ms).
Eigen::VectorXd SampleTimesMs(const SampledSignal& signal);

/// n samples of a periodic signal given over one period of N samples: out_k = period_{k mod N}
/// (e.g. the x raster over a whole frame). Throws InputError when the period is empty or n < 0.
Eigen::VectorXd RepeatPeriodically(const Eigen::VectorXd& period, Eigen::Index n);

/// The raster of Fig. 2: x a triangle from -L/2 to L/2 (forward stroke) and back (return
/// stroke), one period per 1/s_r; y a staircase from -L/2 to L/2 that steps by L/(lines - 1)
/// during each return stroke (a linear ramp over the return stroke) and retraces to -L/2 during
/// the last return of the frame, so that y has the period lines/s_r.
struct RasterTrajectory {
  SampledSignal x;        ///< one x period (periodic)
  SampledSignal y;        ///< one frame (periodic)
  double period_ms = 0;   ///< 1/s_r in ms
  double frame_ms = 0;    ///< lines/s_r in ms
};

/// Builds the raster. Throws InputError (options).
RasterTrajectory RasterScan(const TrajectoryOptions& options);

/// Exact one-step FOH matrices of x' = A x + B u over h with u linear on [t_k, t_k + h]:
/// x_{k+1} = Phi x_k + Gamma0 u_k + Gamma1 (u_{k+1} - u_k), from one matrix exponential of
/// h [[A, B, 0], [0, 0, I/h], [0, 0, 0]] (Phi, Gamma0 = int_0^h e^{A s} ds B, Gamma1 the
/// top-right block).
struct FohStep {
  Eigen::MatrixXd Phi, Gamma0, Gamma1;
};
FohStep MakeFohStep(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double h);

/// Bounded causal solution x(t) = int_{-inf}^t e^{A(t - tau)} B u(tau) dtau at the samples of a
/// SISO input (B n x 1), A Hurwitz. Periodic input: the periodic steady state,
/// x_0 = (I - Phi^N)^-1 x_N|_{x_0 = 0}; aperiodic: rest at -inf, x_0 = -A^-1 B u_0.
/// `extra` further samples are appended (u held at its last value, or wrapped when periodic).
/// Returns n x (N + extra). Throws InputError (sizes, A not Hurwitz).
Eigen::MatrixXd ForwardStates(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const SampledSignal& u,
                              int extra = 0);

/// Bounded anticausal solution z(t) = int_t^inf e^{-A_u (tau - t)} B_u u(tau) dtau (the integral of
/// eq. (19)) for A_u anti-Hurwitz (all Re > 0), by the backward recursion
/// z_k = Psi z_{k+1} + Lambda0 u_k + Lambda1 (u_{k+1} - u_k), Psi = e^{-A_u h} (exact for FOH).
/// Periodic: z_0 = (I - Psi^N)^-1 z_0|_{z_N = 0}; aperiodic: z_{N-1} = A_u^-1 B_u u_{N-1}.
/// Returns n_u x N. Throws InputError (sizes, A_u not anti-Hurwitz).
Eigen::MatrixXd BackwardStates(const Eigen::MatrixXd& A_u, const Eigen::MatrixXd& B_u, const SampledSignal& u);

/// Output of a stable SISO model (A Hurwitz) for the input u, exactly (ForwardStates then C x + D u).
Eigen::VectorXd StableResponse(const sim::StateSpace& sys, const SampledSignal& u);

}  // namespace spm::design
