#include "spm/sim/modal_response.h"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "spm/sim/errors.h"

// LAPACK's balancing (reference LAPACK, liblapack-dev): job "S" scales only, by powers of 2
// (exact), D^-1 A D with row and column norms made comparable. Eigen has no balancing of its own.
// The trailing size_t is gfortran's hidden length of the character argument.
extern "C" void dgebal_(const char* job, const int* n, double* a, const int* lda, int* ilo, int* ihi, double* scale,
                        int* info, size_t);

namespace spm::sim {

namespace {

// A_b = D^-1 A D by dgebal_ (scaling only); returns the diagonal of D.
Eigen::VectorXd BalanceScaling(Eigen::MatrixXd& A) {
  const int n = static_cast<int>(A.rows());
  Eigen::VectorXd scale(n);
  int ilo = 0, ihi = 0, info = 0;
  dgebal_("S", &n, A.data(), &n, &ilo, &ihi, scale.data(), &info, 1);
  if (info != 0) throw NumericalError("balancing failed", "MakeModalSiso dgebal", fmt::format("info {}", info));
  return scale;
}

}  // namespace

ModalSisoResult MakeModalSiso(const StateSpace& sys, double max_condition) {
  Validate(sys, "MakeModalSiso sys");
  Require(sys.NumInputs() == 1 && sys.NumOutputs() == 1, "MakeModalSiso sys", 
          fmt::format("{} outputs x {} inputs", sys.NumOutputs(), sys.NumInputs()), "SISO");
  Require(max_condition > 0.0, "MakeModalSiso max_condition", max_condition, "max_condition > 0");
  ModalSisoResult out;
  ModalSiso& m = out.model;
  m.d = sys.D(0, 0);
  m.ts_s = sys.ts_s;
  m.input_delay_samples = sys.input_delay_samples;
  const int n = sys.NumStates();
  if (n == 0) return out;
  // The eigenvectors of the balanced A_b = D^-1 A D (the realizations of ZPK models are scaled
  // over 40 decades, issue 17: their own eigenvectors have kappa ~ 1e18); the residues are the
  // same with C D, D^-1 B.
  Eigen::MatrixXd Ab = sys.A;
  const Eigen::VectorXd dscale = BalanceScaling(Ab);
  const Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(Ab.cast<Complex>(), true);
  if (es.info() != Eigen::Success) {
    out.status = ModalStatus::kNotConverged;
    out.message = "complex Schur iteration of A did not converge";
    return out;
  }
  const Eigen::MatrixXcd& V = es.eigenvectors();  // columns of unit 2-norm
  const Eigen::PartialPivLU<Eigen::MatrixXcd> lu(V);
  const Eigen::MatrixXcd V_inv = lu.inverse();
  const auto norm1 = [](const Eigen::MatrixXcd& M) { return M.cwiseAbs().colwise().sum().maxCoeff(); };
  m.eigvec_condition = norm1(V) * norm1(V_inv);
  if (!(m.eigvec_condition <= max_condition)) {
    out.status = ModalStatus::kIllConditioned;
    out.message = fmt::format("eigenvector condition {:.3g} above {:.3g}", m.eigvec_condition, max_condition);
    return out;
  }
  m.lambda = es.eigenvalues();
  const Eigen::VectorXcd cv = ((sys.C * dscale.asDiagonal()).cast<Complex>() * V).transpose();
  const Eigen::VectorXcd vb = V_inv * (dscale.cwiseInverse().asDiagonal() * sys.B).cast<Complex>();
  m.residue = cv.cwiseProduct(vb);
  m.residue_abs = m.residue.cwiseAbs();
  return out;
}

ModalResponse ModalFrequencyResponse(const ModalSiso& model, const Eigen::VectorXd& omega) {
  const Eigen::Index n = model.lambda.size();
  const double eps_scale = static_cast<double>(std::max<Eigen::Index>(n, 1)) *
                           std::numeric_limits<double>::epsilon() * model.eigvec_condition;
  ModalResponse out;
  out.response.resize(omega.size());
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    const double w = omega(i);
    if (!std::isfinite(w)) throw InputError("non-finite frequency", fmt::format("ModalFrequencyResponse omega[{}]", i),
                                            ErrorValue(w));
    const bool discrete = model.ts_s > 0.0;
    const Complex s = discrete ? std::polar(1.0, w * model.ts_s) : Complex(0.0, w);
    Complex g = model.d;
    double mass = std::abs(model.d);  // sum of the magnitudes of the terms
    for (Eigen::Index j = 0; j < n; ++j) {
      // r / q as r conj(q) / |q|^2: the grid stays away from the poles of a stable model, so
      // the scaling of the library's complex division (__divdc3) is not needed.
      const Complex q = s - model.lambda(j);
      const double q2 = std::norm(q);
      g += model.residue(j) * std::conj(q) / q2;
      mass += model.residue_abs(j) / std::sqrt(q2);
    }
    if (discrete && model.input_delay_samples != 0) g *= std::polar(1.0, -w * model.ts_s * model.input_delay_samples);
    out.response(i) = g;
    const double e = eps_scale * mass / std::abs(g);
    out.max_rel_error = std::max(out.max_rel_error, std::isfinite(e) ? e : std::numeric_limits<double>::infinity());
  }
  return out;
}

}  // namespace spm::sim
