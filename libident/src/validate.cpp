#include "spm/ident/validate.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <numbers>

#include "spm/sim/conversions.h"
#include "spm/sim/errors.h"
#include "spm/sim/frequency_response.h"

namespace spm::ident {

void FitOptions::Validate() const {
  Require(std::isfinite(min_freq_hz) && min_freq_hz >= 0.0, "FitOptions::min_freq_hz", min_freq_hz,
          "min_freq_hz >= 0");
  Require(std::isfinite(max_freq_hz) && (max_freq_hz == 0.0 || max_freq_hz > min_freq_hz),
          "FitOptions::max_freq_hz", max_freq_hz, "max_freq_hz = 0 or > min_freq_hz");
}

void ModelComparisonOptions::Validate() const {
  Require(std::isfinite(min_freq_hz) && min_freq_hz >= 0.0, "ModelComparisonOptions::min_freq_hz", min_freq_hz,
          "min_freq_hz >= 0");
  Require(std::isfinite(max_freq_hz) && (max_freq_hz == 0.0 || max_freq_hz > min_freq_hz),
          "ModelComparisonOptions::max_freq_hz", max_freq_hz, "max_freq_hz = 0 or > min_freq_hz");
}

ModelFrfComparison CompareModelFrf(const spm::sim::StateSpace& model, const spm::sim::StateSpace& reference,
                                   const Eigen::VectorXd& freq_hz, const ModelComparisonOptions& options) {
  options.Validate();
  const double hi = options.max_freq_hz > 0 ? options.max_freq_hz : std::numeric_limits<double>::infinity();
  const Eigen::VectorXd w = 2.0 * std::numbers::pi * freq_hz;
  ModelFrfComparison c;
  c.reference = spm::sim::FrequencyResponseSiso(reference, w);
  c.model = spm::sim::FrequencyResponseSiso(model, w);
  for (Eigen::Index i = 0; i < freq_hz.size(); ++i) {
    if (freq_hz(i) < options.min_freq_hz || freq_hz(i) > hi) continue;
    if (std::abs(c.reference(i)) == 0.0) {
      throw InputError("reference FRF zero, relative error undefined", "CompareModelFrf reference", ErrorValue(freq_hz(i)));
    }
    c.max_rel_error = std::max(c.max_rel_error, std::abs(c.model(i) - c.reference(i)) / std::abs(c.reference(i)));
    ++c.points;
  }
  return c;
}

FitFigures CompareFrf(const spm::sim::StateSpace& model, const FrfData& data, const FitOptions& options) {
  options.Validate();
  Validate(data);
  spm::sim::Validate(model, "CompareFrf model");
  const double hi = options.max_freq_hz > 0 ? options.max_freq_hz : std::numeric_limits<double>::infinity();
  const FrfData band = Band(data, options.min_freq_hz, hi);
  if (band.freq_hz.size() == 0) {
    throw InputError("no FRF points in the comparison band", data.source,
                     fmt::format("[{}, {}] Hz", options.min_freq_hz, hi));
  }
  const Eigen::VectorXcd g = spm::sim::FrequencyResponseSiso(model, 2.0 * std::numbers::pi * band.freq_hz);
  FitFigures fit;
  fit.points = static_cast<int>(band.freq_hz.size());
  double sw = 0, se = 0, sr = 0, sp = 0;
  for (Eigen::Index k = 0; k < band.freq_hz.size(); ++k) {
    const auto gd = band.response(k);
    if (std::abs(gd) == 0.0) throw InputError("zero FRF point, relative error undefined", band.source, ErrorValue(band.freq_hz(k)));
    const double w = (options.weight_by_coherence && band.coherence.size() != 0) ? band.coherence(k) : 1.0;
    const double e_db = 20.0 * std::log10(std::abs(g(k)) / std::abs(gd));
    const double rel = std::abs(g(k) - gd) / std::abs(gd);
    const double ph = std::arg(g(k) / gd) * 180.0 / std::numbers::pi;
    sw += w; se += w * e_db * e_db; sr += w * rel * rel; sp += w * ph * ph;
    if (std::abs(e_db) > fit.max_mag_error_db) {
      fit.max_mag_error_db = std::abs(e_db);
      fit.max_mag_error_freq_hz = band.freq_hz(k);
    }
  }
  if (sw <= 0) throw InputError("all weights zero in the comparison band", band.source, "coherence 0");
  fit.rms_mag_error_db = std::sqrt(se / sw);
  fit.rms_rel_error = std::sqrt(sr / sw);
  fit.rms_phase_error_deg = std::sqrt(sp / sw);
  return fit;
}

namespace {
void CheckDiscreteSiso(const spm::sim::StateSpace& m, const char* who) {
  spm::sim::Validate(m, who);
  if (!m.IsDiscrete()) throw InputError(std::string(who) + " needs a discrete model", "model.ts_s", ErrorValue(m.ts_s));
  if (m.NumInputs() != 1 || m.NumOutputs() != 1) {
    throw InputError(std::string(who) + " needs a SISO model", "model", fmt::format("{}x{}", m.NumOutputs(), m.NumInputs()));
  }
}
void MapBack(std::complex<double> z, double ts, double& f_hz, double& zeta) {
  if (std::abs(z) == 0.0) { f_hz = 0.0; zeta = 1.0; return; }
  const auto s = std::log(z) / ts;
  f_hz = std::abs(s) / (2.0 * std::numbers::pi);
  zeta = std::abs(s) > 0 ? -s.real() / std::abs(s) : 1.0;
}
}  // namespace

std::vector<ModeRow> ModalTable(const spm::sim::StateSpace& model) {
  CheckDiscreteSiso(model, "ModalTable");
  std::vector<ModeRow> rows;
  if (model.NumStates() == 0) return rows;
  // Residue at a simple pole lambda: (C v)(w^T B) / (w^T v) with right and left eigenvectors,
  // which stays defined when other eigenvalues are defective (the Jordan block of the delay
  // states at z = 0 in G_2).
  Eigen::EigenSolver<Eigen::MatrixXd> es(model.A);
  Eigen::EigenSolver<Eigen::MatrixXd> es_left(model.A.transpose());
  const Eigen::MatrixXcd V = es.eigenvectors();
  const Eigen::MatrixXcd W = es_left.eigenvectors();
  const Eigen::VectorXcd lam = es.eigenvalues();
  const Eigen::VectorXcd lam_left = es_left.eigenvalues();
  const Eigen::MatrixXcd Bc = model.B.cast<std::complex<double>>();
  const Eigen::MatrixXcd Cc = model.C.cast<std::complex<double>>();
  auto residue = [&](Eigen::Index i) {
    Eigen::Index j = 0;
    (lam_left.array() - lam(i)).abs().minCoeff(&j);
    const std::complex<double> wv = (W.col(j).transpose() * V.col(i))(0);
    if (std::abs(wv) == 0.0) return std::numeric_limits<double>::infinity();
    return std::abs((Cc * V.col(i))(0) * (W.col(j).transpose() * Bc)(0) / wv);
  };
  const double scale = std::max(1.0, model.A.norm());
  for (Eigen::Index i = 0; i < lam.size(); ++i) {
    const auto z = lam(i);
    if (std::abs(z) <= 1e-10 * scale) continue;  // delay states
    const bool pair = std::abs(z.imag()) > 1e-9 * std::max(1.0, std::abs(z));
    if (pair && z.imag() < 0) continue;
    ModeRow r;
    r.pole_z = pair ? z : std::complex<double>(z.real(), 0.0);
    r.is_pair = pair;
    MapBack(r.pole_z, model.ts_s, r.freq_hz, r.damping);
    r.residue_magnitude = residue(i);
    r.unstable = std::abs(z) >= 1.0;
    rows.push_back(r);
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.freq_hz < b.freq_hz; });
  return rows;
}

std::vector<ZeroRow> ZeroTable(const spm::sim::StateSpace& model) {
  CheckDiscreteSiso(model, "ZeroTable");
  std::vector<ZeroRow> rows;
  for (const auto& z : spm::sim::TransmissionZeros(model)) {
    ZeroRow r;
    r.zero_z = z;
    MapBack(z, model.ts_s, r.freq_hz, r.damping);
    r.outside_unit_circle = std::abs(z) > 1.0;
    rows.push_back(r);
  }
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.freq_hz < b.freq_hz; });
  return rows;
}

ModelReport ValidateModel(const spm::sim::StateSpace& model, const FrfData& data, const FitOptions& options) {
  ModelReport rep;
  rep.fit = CompareFrf(model, data, options);
  rep.modes = ModalTable(model);
  rep.zeros = ZeroTable(model);
  if (model.NumStates() > 0) rep.spectral_radius = model.A.eigenvalues().cwiseAbs().maxCoeff();
  rep.unstable = rep.spectral_radius >= 1.0;
  for (const auto& z : rep.zeros) rep.non_minimum_phase = rep.non_minimum_phase || z.outside_unit_circle;
  return rep;
}

}  // namespace spm::ident
