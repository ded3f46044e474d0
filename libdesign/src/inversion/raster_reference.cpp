#include "spm/design/inversion/raster_reference.h"

#include <cmath>
#include <fmt/format.h>
#include <unsupported/Eigen/MatrixFunctions>

#include "spm/sim/errors.h"

namespace spm::design {

void TrajectoryOptions::Validate() const {
  Require(std::isfinite(scan_rate_hz) && scan_rate_hz > 0.0, "TrajectoryOptions::scan_rate_hz", scan_rate_hz,
          "scan_rate_hz > 0");
  Require(std::isfinite(scan_size_angstrom) && scan_size_angstrom > 0.0, "TrajectoryOptions::scan_size_angstrom",
          scan_size_angstrom, "scan_size_angstrom > 0");
  Require(lines >= 2, "TrajectoryOptions::lines", lines, "lines >= 2");
  Require(samples_per_period >= 8, "TrajectoryOptions::samples_per_period", samples_per_period,
          "samples_per_period >= 8");
  Require(forward_fraction > 0.0 && forward_fraction < 1.0, "TrajectoryOptions::forward_fraction", forward_fraction,
          "0 < forward_fraction < 1");
  const int nf = static_cast<int>(std::lround(forward_fraction * samples_per_period));
  Require(nf >= 1 && nf <= samples_per_period - 1, "TrajectoryOptions::forward_fraction", forward_fraction,
          "forward and return strokes at least one sample each");
}

RasterTrajectory RasterScan(const TrajectoryOptions& options) {
  options.Validate();
  const int N = options.samples_per_period;
  const int nf = static_cast<int>(std::lround(options.forward_fraction * N));  // breakpoint on the grid
  const int nr = N - nf;
  const double L = options.scan_size_angstrom;
  RasterTrajectory out;
  out.period_ms = 1000.0 / options.scan_rate_hz;
  out.frame_ms = out.period_ms * options.lines;
  const double h = out.period_ms / N;
  out.x.h_ms = h;
  out.x.periodic = true;
  out.x.values.resize(N);
  for (int k = 0; k < N; ++k) {
    out.x.values(k) = k <= nf ? -0.5 * L + L * k / nf : 0.5 * L - L * (k - nf) / static_cast<double>(nr);
  }
  out.y.h_ms = h;
  out.y.periodic = true;
  out.y.values.resize(static_cast<Eigen::Index>(N) * options.lines);
  const double step = L / (options.lines - 1);
  for (int j = 0; j < options.lines; ++j) {
    const double y_line = -0.5 * L + step * j;
    const double y_next = j + 1 < options.lines ? y_line + step : -0.5 * L;  // last return: retrace
    for (int i = 0; i < N; ++i) {
      const double v = i <= nf ? y_line : y_line + (y_next - y_line) * (i - nf) / static_cast<double>(nr);
      out.y.values(static_cast<Eigen::Index>(j) * N + i) = v;
    }
  }
  return out;
}

FohStep MakeFohStep(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double h) {
  const int n = static_cast<int>(A.rows()), m = static_cast<int>(B.cols());
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 2 * m, n + 2 * m);
  M.topLeftCorner(n, n) = A * h;
  M.block(0, n, n, m) = B * h;
  M.block(n, n + m, m, m).setIdentity();
  const Eigen::MatrixXd E = M.exp();
  FohStep s;
  s.Phi = E.topLeftCorner(n, n);
  s.Gamma0 = E.block(0, n, n, m);
  s.Gamma1 = E.block(0, n + m, n, m);
  return s;
}

namespace {

void RequireSignal(const SampledSignal& u, const char* where) {
  Require(u.Size() >= 2, std::string(where) + ".values", u.Size(), "at least 2 samples");
  Require(std::isfinite(u.h_ms) && u.h_ms > 0.0, std::string(where) + ".h_ms", u.h_ms, "h_ms > 0");
  if (!u.values.allFinite()) throw InputError("non-finite sample", std::string(where) + ".values", "NaN/Inf");
}

void RequireHalfPlane(const Eigen::MatrixXd& A, bool stable, const char* where) {
  if (A.rows() == 0) return;
  Eigen::EigenSolver<Eigen::MatrixXd> es(A, false);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const auto l = es.eigenvalues()(i);
    if (stable ? !(l.real() < 0.0) : !(l.real() > 0.0)) {
      throw InputError(stable ? "A must be Hurwitz (all Re < 0)" : "A_u must be anti-Hurwitz (all Re > 0)",
                       where, fmt::format("{}{:+}i", l.real(), l.imag()));
    }
  }
}

Eigen::MatrixXd MatrixPower(Eigen::MatrixXd P, long e) {
  Eigen::MatrixXd R = Eigen::MatrixXd::Identity(P.rows(), P.cols());
  while (e > 0) {
    if (e & 1) R = R * P;
    P = P * P;
    e >>= 1;
  }
  return R;
}

double SampleAt(const SampledSignal& u, long k) {
  const long N = u.Size();
  if (u.periodic) return u.values(((k % N) + N) % N);
  if (k < 0) return u.values(0);
  if (k >= N) return u.values(N - 1);
  return u.values(k);
}

}  // namespace

Eigen::MatrixXd ForwardStates(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const SampledSignal& u,
                              int extra) {
  RequireSignal(u, "ForwardStates(u)");
  Require(A.rows() == A.cols() && B.rows() == A.rows() && B.cols() == 1, "ForwardStates(A, B)",
          fmt::format("A {}x{}, B {}x{}", A.rows(), A.cols(), B.rows(), B.cols()), "A n x n, B n x 1");
  Require(extra >= 0, "ForwardStates(extra)", extra, "extra >= 0");
  RequireHalfPlane(A, true, "ForwardStates(A)");
  const int n = static_cast<int>(A.rows()), N = u.Size();
  Eigen::MatrixXd X(n, N + extra);
  if (n == 0) return X;
  const FohStep s = MakeFohStep(A, B, u.h_ms);
  const Eigen::VectorXd g0 = s.Gamma0.col(0) - s.Gamma1.col(0), g1 = s.Gamma1.col(0);
  Eigen::VectorXd x(n);
  if (u.periodic) {
    x.setZero();
    for (long k = 0; k < N; ++k) x = s.Phi * x + g0 * SampleAt(u, k) + g1 * SampleAt(u, k + 1);
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    x = (I - MatrixPower(s.Phi, N)).partialPivLu().solve(x);
  } else {
    x = -A.partialPivLu().solve(B.col(0)) * u.values(0);
  }
  X.col(0) = x;
  for (long k = 0; k + 1 < N + extra; ++k) {
    x = s.Phi * x + g0 * SampleAt(u, k) + g1 * SampleAt(u, k + 1);
    X.col(k + 1) = x;
  }
  return X;
}

Eigen::MatrixXd BackwardStates(const Eigen::MatrixXd& A_u, const Eigen::MatrixXd& B_u, const SampledSignal& u) {
  RequireSignal(u, "BackwardStates(u)");
  Require(A_u.rows() == A_u.cols() && B_u.rows() == A_u.rows() && B_u.cols() == 1, "BackwardStates(A_u, B_u)",
          fmt::format("A_u {}x{}, B_u {}x{}", A_u.rows(), A_u.cols(), B_u.rows(), B_u.cols()),
          "A_u n x n, B_u n x 1");
  RequireHalfPlane(A_u, false, "BackwardStates(A_u)");
  const int n = static_cast<int>(A_u.rows()), N = u.Size();
  Eigen::MatrixXd Z(n, N);
  if (n == 0) return Z;
  // exp(h [[-A_u, B_u, 0], [0, 0, I/h], [0, 0, 0]]): Psi, Lambda0 and Lambda0 - Lambda1.
  const FohStep s = MakeFohStep(-A_u, B_u, u.h_ms);
  const Eigen::VectorXd l0 = s.Gamma0.col(0), l1 = s.Gamma0.col(0) - s.Gamma1.col(0);
  // z_k = Psi z_{k+1} + l0 u_k + l1 (u_{k+1} - u_k) = Psi z_{k+1} + (l0 - l1) u_k + l1 u_{k+1}.
  const Eigen::VectorXd c0 = l0 - l1, c1 = l1;
  Eigen::VectorXd z(n);
  long last;
  if (u.periodic) {
    z.setZero();
    for (long k = N - 1; k >= 0; --k) z = s.Phi * z + c0 * SampleAt(u, k) + c1 * SampleAt(u, k + 1);
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
    z = (I - MatrixPower(s.Phi, N)).partialPivLu().solve(z);  // z_0 = z_N
    // rerun from z_N = z_0
    last = N;
  } else {
    z = A_u.partialPivLu().solve(B_u.col(0)) * u.values(N - 1);  // int_0^inf e^{-A_u s} ds = A_u^-1
    Z.col(N - 1) = z;
    last = N - 1;
  }
  for (long k = last - 1; k >= 0; --k) {
    z = s.Phi * z + c0 * SampleAt(u, k) + c1 * SampleAt(u, k + 1);
    Z.col(k) = z;
  }
  return Z;
}

Eigen::VectorXd StableResponse(const sim::StateSpace& sys, const SampledSignal& u) {
  sim::Validate(sys, "StableResponse(sys)");
  Require(sys.NumInputs() == 1 && sys.NumOutputs() == 1, "StableResponse(sys)",
          fmt::format("{}x{}", sys.NumOutputs(), sys.NumInputs()), "SISO model");
  const Eigen::MatrixXd X = ForwardStates(sys.A, sys.B, u);
  Eigen::VectorXd y = u.values * sys.D(0, 0);
  if (sys.NumStates() > 0) y += (sys.C * X).row(0).transpose();
  return y;
}


Eigen::VectorXd SampleTimesMs(const SampledSignal& signal) {
  const Eigen::Index n = signal.values.size();
  Eigen::VectorXd t(n);
  for (Eigen::Index k = 0; k < n; ++k) t(k) = signal.h_ms * static_cast<double>(k);
  return t;
}

Eigen::VectorXd RepeatPeriodically(const Eigen::VectorXd& period, Eigen::Index n) {
  Require(period.size() > 0, "RepeatPeriodically(period)", period.size(), "at least one sample");
  Require(n >= 0, "RepeatPeriodically(n)", n, "n >= 0");
  Eigen::VectorXd out(n);
  for (Eigen::Index k = 0; k < n; ++k) out(k) = period(k % period.size());
  return out;
}

}  // namespace spm::design
