#pragma once
// Plug-in repetitive control (RC) of Aridogan, Shan & Leang (ASME JDSMC 2009), Fig. 2(a):
//   e = r - y,  w = e + a,  a = Q(z) z^(m1) z^(-N) w   (signal generator, eq. (2)),
//   PID input e + k_rc z^(m2) a,  u = G_c (e + k_rc z^(m2) a),  y = G_p u,
// which gives E/R of eq. (3) and S_rc of eq. (4). N = T_p / T_s samples per scan period, m1, m2
// the linear phase leads of eq. (1), Q(z) = a / (z + b) the low-pass filter of eq. (15).
// Two implementations of the same law:
//  - RepetitiveController / RcLoop: sample by sample with a circular buffer (Fig. 11), O(N)
//    memory and O(1) work per sample for the RC, O(n_plant^2) for the plant;
//  - RepetitiveToStateSpace / RcLoopStateSpace: the RC block and the whole loop as discrete
//    state-space models with the N - m1 delay states explicit (for analysis and tests).
// Both store s = Q w: since Q is LTI it commutes with the delays, so a[k] = s[k - (N - m1)] and
// z^(m2) a[k] = s[k - (N - m1 - m2)] are two taps of one delay line of s. Q is strictly proper,
// so s[k] depends on w up to k - 1 and the loop is causal whenever N - m1 - m2 >= 1 (the paper's
// 2N-element vector with two counters i, j, Fig. 11(b,c), is the same delay line).
#include <Eigen/Dense>
#include <string>
#include <utility>
#include <vector>

#include "spm/design/repetitive/pid.h"
#include "spm/sim/state_space.h"

namespace spm::design {

/// Low-pass filter of eq. (15), Q(z) = a / (z + b), with |a| + |b| = 1.
struct QFilter {
  double a = 1.0;              ///< numerator a = 1 - p, in (0, 1]
  double b = 0.0;              ///< denominator constant b = -p, in (-1, 0]; pole at z = p = -b
  double sample_time_s = 1e-4; ///< T_s (s)
  double cutoff_hz = 0.0;      ///< -3 dB frequency it was designed for (Hz)
};

/// Q(z) = a / (z + b) from its -3 dB cutoff f_c (eq. (15)). Unit DC gain Q(1) = a / (1 + b) = 1
/// with |a| + |b| = 1 forces a = 1 - p, b = -p with the pole p in [0, 1) (a low-pass; p < 0
/// would be a high-pass). |Q(e^{j theta})|^2 = (1-p)^2 / (1 - 2 p cos theta + p^2) = 1/2 at
/// theta_c = 2 pi f_c T_s gives p^2 - 2 (2 - cos theta_c) p + 1 = 0; its roots are reciprocal and
/// the one inside the unit circle is
///   p = c - sqrt(c^2 - 1),  c = 2 - cos theta_c   (computed as 1 / (c + sqrt(c^2 - 1))).
/// p decreases from 1 (f_c -> 0) to 3 - 2 sqrt(2) = 0.172 (f_c -> Nyquist). 250 Hz at 10 kHz:
/// p = 0.85491, a = 0.14509.
/// Preconditions: 0 < cutoff_hz < 1 / (2 sample_time_s) (below Nyquist), sample_time_s > 0.
/// Throws InputError otherwise.
QFilter DesignQFilter(double cutoff_hz, double sample_time_s);

/// Q as a discrete state-space model: A = [-b], B = [a], C = [1], D = [0] (the state is the
/// output s = Q w). Throws InputError for a, b not finite or sample_time_s <= 0.
sim::StateSpace QFilterToStateSpace(const QFilter& q);

/// Q(e^{j omega T_s}) at each angular frequency omega (rad/s).
Eigen::VectorXcd QFilterResponse(const QFilter& q, const Eigen::VectorXd& omega_rad_per_s);

/// N = T_p / T_s = 1 / (scan_rate_hz sample_time_s), the samples per scan period.
/// Throws InputError unless it is an integer >= 2 to 1e-9 relative (no rounding: a scan rate
/// whose period is not a whole number of samples cannot be tracked by the z^-N generator).
int SamplesPerPeriod(double scan_rate_hz, double sample_time_s);

/// The causality rule of the leads: m1 + m2 < N. The correction k_rc z^(m2) a reaches the PID
/// input through z^(m1 + m2 - N) (eq. (2) times z^(m2)), a delay only when m1 + m2 < N; with Q
/// strictly proper the loop is then causal (rc_loop.h header comment). Computed in long, so
/// no overflow for any int m1, m2.
bool LeadsWithinPeriod(int m1, int m2, int samples_per_period);

/// Throws InputError("Violated constraint: m1 + m2 < N (causal delay z^(m1+m2-N))", where,
/// "m1 + m2 = S, N = N<context>") unless LeadsWithinPeriod(m1, m2, samples_per_period); `context`
/// (e.g. " at scan_hz = 25") is appended to the value. The one check of that rule (RcOptions,
/// RcParameters and the stages' grids call it).
void RequireLeadsWithinPeriod(int m1, int m2, int samples_per_period, const std::string& where,
                              const std::string& context = "");

/// Parameters of the RC loop of Fig. 2(a) (section "rc" of a study).
struct RcOptions {
  double krc = 0.4;          ///< RC gain k_rc (dimensionless); > 0 (paper: 0.4, 1.1)
  int m1 = 0;                ///< phase lead z^m1 in the RC loop (samples); >= 0 (paper: 6)
  int m2 = 0;                ///< phase lead z^m2 on the RC output (samples); >= 0 (paper: 0, 7)
  double q_cutoff_hz = 250.0;  ///< -3 dB cutoff of Q(z), eq. (15) (Hz); (0, Nyquist)

  /// Checks the constraints that need no context (krc > 0, m1, m2 >= 0, q_cutoff_hz > 0);
  /// throws InputError "Violated constraint: ..." naming rc.<field>.
  void Validate() const;
  /// Validate() plus the constraints tied to the loop: m1 + m2 < N (causal delay z^(m1+m2-N)),
  /// N >= 2 and q_cutoff_hz < 1 / (2 T_s). Throws InputError.
  void ValidateFor(int samples_per_period, double sample_time_s) const;

  template <class V>
  void VisitFields(V&& v) {
    v("krc", krc, "", "RC gain k_rc of Fig. 2(a); > 0");
    v("m1", m1, "samples", "phase lead z^m1 inside the RC loop, eq. (1); >= 0, m1 + m2 < N");
    v("m2", m2, "samples", "phase lead z^m2 on the RC output, eq. (1); >= 0, m1 + m2 < N");
    v("q_cutoff_hz", q_cutoff_hz, "Hz", "-3 dB cutoff of Q(z) = a/(z+b), eq. (15); (0, Nyquist)");
  }
};

/// The RC block of Fig. 2(a) sample by sample (Fig. 11), from the tracking error e to the
/// correction c = k_rc z^(m2) a that is added to e at the PID input. Circular buffer of the
/// D + 1 = N - m1 + 1 latest values s[k - D .. k] of s = Q w (O(1) work per sample):
///   c[k] = k_rc s[k - D + m2],  a[k] = s[k - D],  s[k+1] = -b s[k] + a_Q (a[k] + e[k]).
/// Zero initial state (the generator starts empty: c[k] = 0 for k <= N - m1 - m2, since Q is
/// strictly proper and s[0] = 0).
class RepetitiveController {
 public:
  /// An inactive controller (Correction() = 0 forever), for loops without RC.
  RepetitiveController();
  /// Throws InputError when rc.ValidateFor(samples_per_period, sample_time_s) fails.
  RepetitiveController(const RcOptions& rc, int samples_per_period, double sample_time_s);

  /// The correction c[k] (available before e[k] is known: the RC is strictly causal).
  double Correction() const { return krc_ * buf_[Tap(plug_offset_)]; }

  /// Consumes e[k], returns c[k] and advances to k + 1.
  double Step(double e) {
    const double c = Correction();
    const double a = buf_[Tap(1)];  // s[k - D], the slot written next
    const double s_next = qpole_ * buf_[head_] + qgain_ * (a + e);
    head_ = (head_ + 1 == len_) ? 0 : head_ + 1;
    buf_[head_] = s_next;
    return c;
  }
  /// Zero state.
  void Reset();
  int DelayStates() const { return len_ - 1; }  ///< D = N - m1
  const QFilter& Filter() const { return q_; }

 private:
  // Buffer slot of s[k - D - 1 + offset]: offset 1 is s[k - D], offset D + 1 is s[k] (= head_).
  int Tap(int offset) const {
    const int i = head_ + offset;
    return i >= len_ ? i - len_ : i;
  }
  QFilter q_;
  double krc_, qpole_, qgain_;
  int len_, plug_offset_, head_ = 0;
  std::vector<double> buf_;
};

/// The RC block from e to c = k_rc z^(m2) a as a discrete state-space model (SISO, ts_s = T_s)
/// with D + 1 = N - m1 + 1 states x = [s[k]; s[k-1]; ...; s[k-D]]:
///   s[k+1] = -b s[k] + a_Q (s[k-D] + e[k]),  shift,  c[k] = k_rc s[k - D + m2],  D = 0.
/// Transfer function k_rc z^(m2) H / (1 - H), H = Q z^(m1 - N) (eq. (2) times k_rc z^(m2)).
/// Throws InputError as RepetitiveController.
sim::StateSpace RepetitiveToStateSpace(const RcOptions& rc, int samples_per_period, double sample_time_s);

/// The controller of Fig. 2(a) from the error e to the plant input u, C_rc = G_c (1 + RC)
/// (sim::Parallel of the RC block and 1, then sim::Series with G_c): state [x_RC (D+1); x_PID (2)].
/// Its product with G_p is the open loop whose margins the stage reports.
/// Throws InputError as RepetitiveController and PidToStateSpace.
sim::StateSpace RcControllerStateSpace(const PidOptions& pid, const RcOptions& rc, int samples_per_period);

/// The frequency response of RcControllerStateSpace in closed form, at z = e^{j omega T_s}:
///   C_rc(z) = G_c(z) (1 + k_rc z^(m2) H / (1 - H)),  H = Q(z) z^(m1 - N),
/// the bracket of the open loop L = G_o [1 + k_rc P_2 H / (1 - H)] of eq. (3) (E/R = 1 / (1 + L)),
/// G_c from PidToStateSpace (sim::FrequencyResponseSiso, 2 states), Q of eq. (15) and the delay
/// z^(m1 - N) = e^{-j (N - m1) omega T_s} evaluated directly: O(1) per frequency instead of the
/// O(N^2) of a resolvent of the N - m1 + 3 state realization (N = 400: ~10^5 times cheaper),
/// equal to it to rounding. Where H = 1 (omega = 0 with Q(1) = 1: the internal model's pole on
/// the circle) the value is not finite. Sizes: omega n (rad/s), result n.
/// Throws InputError as RcControllerStateSpace (options, m1 + m2 < N) and for a non-finite omega.
Eigen::VectorXcd RcControllerResponse(const PidOptions& pid, const RcOptions& rc, int samples_per_period,
                                      const Eigen::VectorXd& omega_rad_per_s);

/// The closed loop of Fig. 2(a) from r to y as one state-space model built with libsim's
/// interconnections: C_rc = G_c (1 + RC) (sim::Parallel, sim::Series), y = G_p C_rc e closed by
/// sim::Feedback with unit negative feedback. State [x_RC (D+1); x_PID (2); x_plant (n)].
/// Preconditions: plant discrete SISO with ts_s equal to pid.sample_time_s (1e-12 relative).
/// Throws InputError (options, plant, sample time mismatch).
sim::StateSpace RcLoopStateSpace(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc,
                                 int samples_per_period);

/// The PID loop without RC from r to y: Feedback(Series(G_c, G_p), 1). State [x_PID; x_plant].
/// Throws InputError as RcLoopStateSpace.
sim::StateSpace PidLoopStateSpace(const sim::StateSpace& plant, const PidOptions& pid);

/// The whole loop of Fig. 2(a) sample by sample: plant (exact discrete model, its input delay
/// appended as states), PidController, RepetitiveController (optional). Per sample:
///   y[k] = C x[k] + D u[k],  e = r - y,  c = RC correction,  u = G_c(e + c),  x[k+1] = A x + B u,
/// with the algebraic loop of a plant feedthrough D != 0 solved exactly (scalar).
/// Work per sample O(n^2) for the plant (dense n x n, n = plant states; the zero leading and
/// trailing entries of each row of A and of C are skipped; two adjacent rows with the same
/// nonzero span, as the 2 x 2 blocks of a modal plant have, are summed in the two lanes of one
/// SIMD register, the same arithmetic per row as the scalar sum), O(1) for PID and RC.
class RcLoop {
 public:
  /// RC loop. Throws InputError (options, plant not discrete SISO, sample time mismatch,
  /// singular algebraic loop 1 + D_p D_c = 0).
  RcLoop(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc, int samples_per_period);
  /// PID loop only (no RC). Same throws.
  RcLoop(const sim::StateSpace& plant, const PidOptions& pid);

  /// Consumes r[k], computes y[k], e[k], u[k] and advances to k + 1. Returns y[k].
  double Step(double r);
  double LastError() const { return e_; }    ///< e[k] = r[k] - y[k] of the last Step
  double LastControl() const { return u_; }  ///< u[k] of the last Step
  double LastCorrection() const { return c_; }  ///< RC correction c[k] of the last Step (0 without RC)
  void Reset();
  bool HasRc() const { return has_rc_; }

 private:
  friend class RcLoopPair;
  void Init(const sim::StateSpace& plant, const PidOptions& pid);
  // Given cx = C x[k]: y[k] (the algebraic loop solved), e_, c_, u_, and the RC and PID
  // advanced to k + 1 (everything of Step but the plant's state update). Returns y[k].
  double Output(double cx, double r);
  // pairs_, single_rows_ and pair_a_ from A_ and row_span_ (see Step).
  void PairRows();
  // Rows `row` and `row + 1` of A with the same span [lo, hi); their entries interleaved in
  // pair_a_ from `offset`: A(row, lo), A(row + 1, lo), A(row, lo + 1), ...
  struct RowPair {
    int row, lo, hi;
    size_t offset;
  };
  int n_ = 0;
  std::vector<double> A_, B_, C_, x_, xn_;  // A_ row-major n x n
  std::vector<std::pair<int, int>> row_span_;  // [first, last + 1) of the nonzeros of row i of A
  std::pair<int, int> c_span_{0, 0};            // the same for C
  std::vector<RowPair> pairs_;                  // adjacent rows with equal spans
  std::vector<int> single_rows_;                // the other rows
  std::vector<double> pair_a_;                  // the pairs' entries, interleaved
  double dp_ = 0.0, inv_loop_ = 1.0;
  PidController pid_;
  bool has_rc_ = false;
  RepetitiveController rc_;
  double e_ = 0.0, u_ = 0.0, c_ = 0.0;
};

/// Two RcLoops with the same plant stepped side by side, each loop's state in one lane of a SIMD
/// register (the PIDs and RCs of the two stay their own): every lane does the operations of
/// RcLoop::Step in the same order, so both outputs are bit-identical to stepping each loop
/// alone, while the two independent chains of additions overlap (RcLoop::Step is bound by the
/// latency of its row sums). The pair takes the loops' current states; Release() hands the
/// states back, after which each loop can go on alone with RcLoop::Step.
class RcLoopPair {
 public:
  /// Throws InputError unless a and b have the same plant (A, B, C, D bit for bit).
  RcLoopPair(RcLoop& a, RcLoop& b);
  /// RcLoop::Step of both loops on r[k]; y[0], y[1] = their outputs y[k].
  void Step(double r, double y[2]);
  /// Writes the states back into the two loops.
  void Release();

 private:
  RcLoop& a_;
  RcLoop& b_;
  std::vector<double> x_, xn_;  // interleaved: x_[2 i + l] = state i of loop l (a: 0, b: 1)
};

/// Trajectories of a loop simulation (one entry per sample).
struct LoopTrajectory {
  Eigen::VectorXd y;  ///< output y[k]
  Eigen::VectorXd e;  ///< tracking error r[k] - y[k]
  Eigen::VectorXd u;  ///< plant input u[k]
  Eigen::VectorXd c;  ///< RC correction c[k] (zeros without RC)
};

/// Simulates RcLoop from zero state over the reference r (samples at T_s). Throws as RcLoop,
/// and InputError for a non-finite reference sample.
LoopTrajectory SimulateRcLoop(const sim::StateSpace& plant, const PidOptions& pid, const RcOptions& rc,
                              int samples_per_period, const Eigen::VectorXd& r);

/// Simulates the PID loop without RC. Throws as SimulateRcLoop.
LoopTrajectory SimulatePidLoop(const sim::StateSpace& plant, const PidOptions& pid, const Eigen::VectorXd& r);

}  // namespace spm::design
