#include "spm/ident/modal.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "spm/sim/errors.h"

namespace spm::ident {

std::complex<double> PairPole(const ModalModel::Pair& pair, double ts_s) {
  const double wd = pair.omega_n_rad_s * std::sqrt(std::max(0.0, 1.0 - pair.zeta * pair.zeta));
  return std::exp(std::complex<double>(-pair.zeta * pair.omega_n_rad_s, wd) * ts_s);
}

ModalModel ToModal(const spm::sim::StateSpace& sys) {
  spm::sim::Validate(sys, "ToModal model");
  if (!sys.IsDiscrete()) throw InputError("ToModal needs a discrete model", "model.ts_s", ErrorValue(sys.ts_s));
  if (sys.NumInputs() != 1 || sys.NumOutputs() != 1) {
    throw InputError("ToModal needs a SISO model", "model", std::to_string(sys.NumOutputs()) + "x" +
                                                               std::to_string(sys.NumInputs()));
  }
  ModalModel m;
  m.ts_s = sys.ts_s;
  m.delay_samples = sys.input_delay_samples;
  m.d = sys.D(0, 0);
  if (sys.NumStates() == 0) return m;
  Eigen::EigenSolver<Eigen::MatrixXd> es(sys.A);
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::MatrixXcd Vi = V.inverse();
  const Eigen::VectorXcd cv = (sys.C.cast<std::complex<double>>() * V).transpose();
  const Eigen::VectorXcd wb = Vi * sys.B.cast<std::complex<double>>();
  for (Eigen::Index i = 0; i < lam.size(); ++i) {
    const auto l = lam(i);
    const auto R = cv(i) * wb(i);
    if (std::abs(l.imag()) > 1e-9 * std::max(1.0, std::abs(l))) {
      if (l.imag() < 0) continue;
      const std::complex<double> s = std::log(l) / sys.ts_s;
      ModalModel::Pair p;
      p.omega_n_rad_s = std::abs(s);
      p.zeta = -s.real() / std::abs(s);
      p.residue = R;
      m.pairs.push_back(p);
    } else {
      m.reals.push_back({l.real(), R.real()});
    }
  }
  std::sort(m.pairs.begin(), m.pairs.end(),
            [](const auto& a, const auto& b) { return a.omega_n_rad_s < b.omega_n_rad_s; });
  std::sort(m.reals.begin(), m.reals.end(), [](const auto& a, const auto& b) { return a.pole_z < b.pole_z; });
  return m;
}

spm::sim::StateSpace FromModal(const ModalModel& m) {
  const int n = m.NumStates();
  spm::sim::StateSpace s;
  s.A = Eigen::MatrixXd::Zero(n, n);
  s.B = Eigen::MatrixXd::Zero(n, 1);
  s.C = Eigen::MatrixXd::Zero(1, n);
  s.D = Eigen::MatrixXd::Constant(1, 1, m.d);
  s.ts_s = m.ts_s;
  s.input_delay_samples = m.delay_samples;
  int k = 0;
  for (const auto& p : m.pairs) {
    const auto l = PairPole(p, m.ts_s);
    s.A(k, k) = l.real();
    s.A(k, k + 1) = -l.imag();
    s.A(k + 1, k) = l.imag();
    s.A(k + 1, k + 1) = l.real();
    s.B(k, 0) = 1.0;
    s.C(0, k) = 2.0 * p.residue.real();
    s.C(0, k + 1) = -2.0 * p.residue.imag();
    k += 2;
  }
  for (const auto& r : m.reals) {
    s.A(k, k) = r.pole_z;
    s.B(k, 0) = 1.0;
    s.C(0, k) = r.residue;
    ++k;
  }
  return s;
}

Eigen::VectorXcd ModalResponse(const ModalModel& m, const Eigen::VectorXd& freq_hz) {
  Eigen::VectorXcd g(freq_hz.size());
  std::vector<std::complex<double>> poles;
  for (const auto& p : m.pairs) poles.push_back(PairPole(p, m.ts_s));
  for (Eigen::Index k = 0; k < freq_hz.size(); ++k) {
    const double wt = 2.0 * std::numbers::pi * freq_hz(k) * m.ts_s;
    const std::complex<double> z = std::polar(1.0, wt);
    std::complex<double> acc = m.d;
    for (size_t i = 0; i < m.pairs.size(); ++i) {
      acc += m.pairs[i].residue / (z - poles[i]) + std::conj(m.pairs[i].residue) / (z - std::conj(poles[i]));
    }
    for (const auto& r : m.reals) acc += r.residue / (z - r.pole_z);
    g(k) = acc * std::polar(1.0, -wt * m.delay_samples);
  }
  return g;
}

}  // namespace spm::ident
