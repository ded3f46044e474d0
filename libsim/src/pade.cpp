#include "spm/sim/pade.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "spm/sim/errors.h"

namespace spm::sim {

ComplexVector PadePoles(double tau_s, int order) {
  Require(std::isfinite(tau_s) && tau_s > 0.0, "PadePoles tau_s", tau_s, "tau_s > 0");
  Require(order >= 1 && order <= 10, "PadePoles order", order, "1 <= order <= 10");
  // Coefficients of the denominator in x = s tau, ascending: c_k = (2n-k)! n! / ((2n)! k! (n-k)!).
  const int n = order;
  std::vector<double> c(n + 1);
  for (int k = 0; k <= n; ++k) {
    double v = 1.0;  // (2n-k)! n! / ((2n)! k! (n-k)!) by products
    for (int i = 0; i < k; ++i) v *= static_cast<double>(n - i) / static_cast<double>((2 * n - i) * (i + 1));
    c[k] = v;
  }
  // Companion matrix of the monic polynomial x^n + (c_{n-1}/c_n) x^{n-1} + ... + c_0/c_n.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) M(i, i - 1) = 1.0;
  for (int i = 0; i < n; ++i) M(i, n - 1) = -c[i] / c[n];
  Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  ComplexVector poles;
  for (int i = 0; i < n; ++i) {
    Complex x = es.eigenvalues()(i);
    if (std::abs(x.imag()) < 1e-12 * std::abs(x)) x = Complex(x.real(), 0.0);
    poles.push_back(x / tau_s);
  }
  // Exact conjugate pairs (the converters check them to 1e-9).
  for (auto& p : poles) {
    if (p.imag() < 0.0) {
      for (const auto& q : poles) {
        if (q.imag() > 0.0 && std::abs(q - std::conj(p)) < 1e-8 * std::abs(p)) p = std::conj(q);
      }
    }
  }
  std::sort(poles.begin(), poles.end(), [](const Complex& a, const Complex& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  return poles;
}

}  // namespace spm::sim
