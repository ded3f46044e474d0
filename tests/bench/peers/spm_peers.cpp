// spm_peers: the problems of `make bench-peers` (scripts/bench_peers.sh), solved here and by GNU
// Octave (tests/bench/peers/peers.m) in the same run.
//   spm_peers export DIR   writes the four problems to DIR as ASCII matrices (17 significant
//                          digits, one row per line: Octave's load -ascii reads them), solves
//                          them in C++ (median wall time of a few runs) and writes the C++
//                          solutions and cpp_times.txt;
//   spm_peers compare DIR  reads both sides' solutions and times (Octave's: *_oct.txt,
//                          oct_times.txt) and prints one line per problem: the two times, their
//                          ratio and the accuracy of each side, measured by the same C++ code
//                          for both (cost of the condensed QP and its constraint violation,
//                          tracking-error difference, DARE residual, pole error).
// The problems: (1) the condensed CLQR QP (29)-(30) of the stored afm_clqr study move
// (tests/design/data/clqr_afm_move1_zero118hz.txt, N = 400, 12 states): C++ SolveClqr riccati,
// Octave qp; (2) the afm_rc PID + RC loop (the study's calibrated surrogate, krc 0.4, m1 6,
// m2 0, Q cutoff 250 Hz) over 20 periods of the 25 Hz prefiltered triangle: C++ SimulateRcLoop,
// Octave a sample-by-sample script; (3) the DARE of the same move (A, B, Q, R): C++ SolveDare
// (Schur), Octave dare; (4) pole placement on the move's (A, B) at 0.9 times the open-loop
// eigenvalues: C++ PlacePoles, Octave place.
// Exit codes: 0 done, 2 bad arguments or a missing/malformed file, 1 a solver failed.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "clqr_stored_move.h"
#include "rc_study_plant.h"
#include "spm/design/inversion/root_locus.h"
#include "spm/design/lq/clqr.h"
#include "spm/design/lq/pole_placement.h"
#include "spm/design/lq/riccati.h"
#include "spm/design/repetitive/rc_loop.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/plants/picoplus_tube.h"
#include "spm/sim/discretize.h"

namespace {

namespace fs = std::filesystem;
using namespace spm;

constexpr int kDareRuns = 20, kPlaceRuns = 20, kClqrRuns = 5, kRcRuns = 5;
constexpr double kPlaceRadiusFactor = 0.9;  // requested poles: 0.9 x the open-loop eigenvalues
constexpr double kRcScanHz = 25.0;          // the afm_rc study's scan rate and reference
constexpr int kRcPeriods = 20;
constexpr double kRcPrefilterHz = 250.0;
constexpr double kRcAmplitude = 25.0 / 96.0;  // as bench_rc.cpp (the +-25 um scan over the gain)

struct ToolError : std::runtime_error {
  int code;
  ToolError(int c, const std::string& what) : std::runtime_error(what), code(c) {}
};

void WriteMatrix(const fs::path& file, const Eigen::MatrixXd& M) {
  std::ofstream out(file);
  char buf[40];
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      std::snprintf(buf, sizeof buf, "%s%.17g", j ? " " : "", M(i, j));
      out << buf;
    }
    out << '\n';
  }
  if (!out) throw ToolError(2, "cannot write " + file.string());
}

// Reads a whitespace-separated numeric matrix, one row per line (Octave's save -ascii, dlmwrite).
Eigen::MatrixXd ReadMatrix(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw ToolError(2, "cannot open " + file.string());
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    std::istringstream ls(line);
    std::vector<double> row;
    for (std::string word; ls >> word;) {
      char* end = nullptr;
      row.push_back(std::strtod(word.c_str(), &end));
      if (*end != '\0') throw ToolError(2, file.string() + ": not a number: " + word);
    }
    if (!row.empty()) rows.push_back(row);
  }
  if (rows.empty()) throw ToolError(2, file.string() + ": empty");
  Eigen::MatrixXd M(rows.size(), rows[0].size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].size() != rows[0].size()) throw ToolError(2, file.string() + ": ragged rows");
    for (size_t j = 0; j < rows[i].size(); ++j) M(i, j) = rows[i][j];
  }
  return M;
}

// Median wall time (ms) of `runs` calls of f.
double MedianMs(int runs, const std::function<void()>& f) {
  std::vector<double> ms;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms.size() % 2 ? ms[ms.size() / 2] : 0.5 * (ms[ms.size() / 2 - 1] + ms[ms.size() / 2]);
}

// The stored move with a symmetric Q (the file's Q is symmetric to rounding; Octave's dare
// insists on exact symmetry, so both sides get the same symmetrized matrix).
test::StoredClqrMove StoredMove() {
  auto m = test::LoadStoredClqrMove("clqr_afm_move1_zero118hz.txt");
  m.pb.Q = 0.5 * (m.pb.Q + m.pb.Q.transpose()).eval();
  m.opt.formulation = design::ClqrFormulation::kRiccati;
  return m;
}

// (1) The condensed QP of the move: min (1/2) U'HU + g'U + c, lo <= U <= hi,
// |U(k) - U(k-1)| <= du for k = 1..N-1 (the paper's (28e): the first step free).
double ExportClqr(const fs::path& dir) {
  const auto m = StoredMove();
  const auto n = m.pb.A.rows();
  const Eigen::VectorXd g = (Eigen::MatrixXd::Identity(n, n) - m.pb.A).lu().solve(m.pb.B);
  const double u_ss = m.pb.y_ref / (m.pb.C * g)(0, 0);
  const Eigen::VectorXd x_e0 = m.pb.x0 - g * u_ss;
  const auto qp = design::CondenseClqr(m.pb.A, m.pb.B, m.pb.Q, m.pb.R, m.pb.Q_p, x_e0, m.opt.horizon);
  WriteMatrix(dir / "clqr_H.txt", qp.H);
  WriteMatrix(dir / "clqr_g.txt", qp.g);
  Eigen::RowVectorXd bounds(4);
  bounds << -m.opt.u_max_v - u_ss, m.opt.u_max_v - u_ss, m.opt.slew_max_v_per_sample, qp.constant;
  WriteMatrix(dir / "clqr_bounds.txt", bounds);  // lo hi du constant
  design::ClqrSolution sol;
  const double ms = MedianMs(kClqrRuns, [&] { sol = design::SolveClqr(m.pb, m.opt); });
  if (!sol.Ok()) throw ToolError(1, "SolveClqr: " + sol.message);
  WriteMatrix(dir / "clqr_u_cpp.txt", sol.u_bar);
  return ms;
}

// (2) The afm_rc loop: plant (delay as states, so that the script needs no delay line of its
// own), PID gains, RC parameters and Q(z), the reference.
double ExportRc(const fs::path& dir) {
  const plants::RcPlantOptions p = test::AfmRcStudyPlant();
  const sim::StateSpace plant = plants::RcPlantDiscrete(p);
  const sim::StateSpace g = sim::AppendDelayStates(plant);
  design::PidOptions pid;
  pid.sample_time_s = plant.ts_s;
  design::RcOptions rc;
  rc.krc = 0.4;
  rc.m1 = 6;
  rc.m2 = 0;
  rc.q_cutoff_hz = 250.0;
  const int N = design::SamplesPerPeriod(kRcScanHz, plant.ts_s);
  const design::QFilter q = design::DesignQFilter(rc.q_cutoff_hz, plant.ts_s);
  const Eigen::VectorXd r = design::PrefilteredTriangle(kRcAmplitude, kRcScanHz, plant.ts_s, kRcPeriods, kRcPrefilterHz);
  WriteMatrix(dir / "rc_A.txt", g.A);
  WriteMatrix(dir / "rc_B.txt", g.B);
  WriteMatrix(dir / "rc_C.txt", g.C);
  WriteMatrix(dir / "rc_D.txt", g.D);
  Eigen::RowVectorXd params(10);
  params << pid.kp, pid.ki_per_s, pid.kd_s, pid.sample_time_s, rc.krc, rc.m1, rc.m2, q.a, q.b, N;
  WriteMatrix(dir / "rc_params.txt", params);  // kp ki kd ts krc m1 m2 qa qb N
  WriteMatrix(dir / "rc_r.txt", r);
  design::LoopTrajectory t;
  const double ms = MedianMs(kRcRuns, [&] { t = design::SimulateRcLoop(plant, pid, rc, N, r); });
  WriteMatrix(dir / "rc_e_cpp.txt", t.e);
  return ms;
}

// (3) The DARE of the move's (A, B, Q, R).
double ExportDare(const fs::path& dir) {
  const auto m = StoredMove();
  WriteMatrix(dir / "dare_A.txt", m.pb.A);
  WriteMatrix(dir / "dare_B.txt", m.pb.B);
  WriteMatrix(dir / "dare_Q.txt", m.pb.Q);
  WriteMatrix(dir / "dare_R.txt", m.pb.R);
  design::RiccatiResult res;
  const double ms = MedianMs(kDareRuns, [&] { res = design::SolveDare(m.pb.A, m.pb.B, m.pb.Q, m.pb.R); });
  if (!res.Ok()) throw ToolError(1, "SolveDare: " + res.message);
  WriteMatrix(dir / "dare_P_cpp.txt", res.P);
  return ms;
}

// Requested poles of (4): kPlaceRadiusFactor times eig(A) (conjugate pairs stay pairs).
sim::ComplexVector PlacePolesRequested(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd ev = A.eigenvalues();
  sim::ComplexVector p;
  for (Eigen::Index i = 0; i < ev.size(); ++i) p.push_back(kPlaceRadiusFactor * ev(i));
  return p;
}

// (4) Pole placement on the move's (A, B).
double ExportPlace(const fs::path& dir) {
  const auto m = StoredMove();
  const sim::ComplexVector p = PlacePolesRequested(m.pb.A);
  Eigen::MatrixXd P(p.size(), 2);
  for (size_t i = 0; i < p.size(); ++i) P.row(i) << p[i].real(), p[i].imag();
  WriteMatrix(dir / "place_A.txt", m.pb.A);
  WriteMatrix(dir / "place_B.txt", m.pb.B);
  WriteMatrix(dir / "place_p.txt", P);  // re im
  design::PolePlacementResult res;
  const double ms = MedianMs(kPlaceRuns, [&] { res = design::PlacePoles(m.pb.A, m.pb.B, p); });
  WriteMatrix(dir / "place_K_cpp.txt", res.K);
  return ms;
}

void Export(const fs::path& dir) {
  fs::create_directories(dir);
  std::ofstream times(dir / "cpp_times.txt");
  times << "clqr " << ExportClqr(dir) << "\nrc " << ExportRc(dir) << "\ndare " << ExportDare(dir) << "\nplace "
        << ExportPlace(dir) << '\n';
  if (!times) throw ToolError(2, "cannot write " + (dir / "cpp_times.txt").string());
}

std::map<std::string, double> ReadTimes(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw ToolError(2, "cannot open " + file.string());
  std::map<std::string, double> t;
  for (std::string key; in >> key;) in >> t[key];
  return t;
}

// Cost (28a) of U through the condensed QP, and its worst constraint violation (V).
std::pair<double, double> ClqrCostAndViolation(const fs::path& dir, const Eigen::VectorXd& U) {
  const Eigen::MatrixXd H = ReadMatrix(dir / "clqr_H.txt");
  const Eigen::VectorXd g = ReadMatrix(dir / "clqr_g.txt");
  const Eigen::RowVectorXd b = ReadMatrix(dir / "clqr_bounds.txt");
  if (U.size() != H.rows()) throw ToolError(2, "CLQR solution of the wrong size");
  double viol = 0.0;
  for (Eigen::Index k = 0; k < U.size(); ++k) {
    viol = std::max({viol, b(0) - U(k), U(k) - b(1)});
    if (k > 0) viol = std::max(viol, std::abs(U(k) - U(k - 1)) - b(2));
  }
  return {0.5 * U.dot(H * U) + g.dot(U) + b(3), viol};
}

double PoleError(const fs::path& dir, const Eigen::MatrixXd& K) {
  const Eigen::MatrixXd A = ReadMatrix(dir / "place_A.txt"), B = ReadMatrix(dir / "place_B.txt");
  const Eigen::MatrixXd P = ReadMatrix(dir / "place_p.txt");
  const Eigen::VectorXcd ev = (A - B * K).eigenvalues();
  sim::ComplexVector requested, achieved(ev.data(), ev.data() + ev.size());
  for (Eigen::Index i = 0; i < P.rows(); ++i) requested.emplace_back(P(i, 0), P(i, 1));
  return design::MatchedRelativeDistance(requested, achieved);
}

void PrintLine(const std::string& name, double cpp_ms, double oct_ms, const std::string& accuracy) {
  std::printf("  %-40s C++ %9.4g ms  Octave %9.4g ms  Octave/C++ %8.3g  %s\n", name.c_str(), cpp_ms, oct_ms,
              oct_ms / cpp_ms, accuracy.c_str());
}

std::string Format(const char* fmt, double a, double b, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, a, b, c);
  return buf;
}

void Compare(const fs::path& dir) {
  const auto cpp = ReadTimes(dir / "cpp_times.txt"), oct = ReadTimes(dir / "oct_times.txt");
  for (const char* k : {"clqr", "rc", "dare", "place"})
    if (!cpp.count(k) || !oct.count(k)) throw ToolError(2, std::string("no time for ") + k);
  std::printf("Peers (median wall time of each side in this run; accuracy of both measured by the same C++ code):\n");
  const auto [cost_c, viol_c] = ClqrCostAndViolation(dir, ReadMatrix(dir / "clqr_u_cpp.txt"));
  const auto [cost_o, viol_o] = ClqrCostAndViolation(dir, ReadMatrix(dir / "clqr_u_oct.txt"));
  PrintLine("CLQR N=400 (riccati / qp)", cpp.at("clqr"), oct.at("clqr"),
            Format("cost C++ %.8f Octave %.8f (Octave - C++ %.2e)", cost_c, cost_o, cost_o - cost_c) +
                Format(", violation C++ %.1e Octave %.1e V", viol_c, viol_o));
  const Eigen::VectorXd e_c = ReadMatrix(dir / "rc_e_cpp.txt"), e_o = ReadMatrix(dir / "rc_e_oct.txt");
  const Eigen::VectorXd r = ReadMatrix(dir / "rc_r.txt");
  if (e_c.size() != e_o.size()) throw ToolError(2, "RC trajectories of different lengths");
  PrintLine("RC loop 20 x 400 samples (loop/script)", cpp.at("rc"), oct.at("rc"),
            Format("max |e_Octave - e_C++| / max |r| = %.2e (%g samples)",
                   (e_o - e_c).cwiseAbs().maxCoeff() / r.cwiseAbs().maxCoeff(), static_cast<double>(e_c.size())));
  const Eigen::MatrixXd A = ReadMatrix(dir / "dare_A.txt"), B = ReadMatrix(dir / "dare_B.txt");
  const Eigen::MatrixXd Q = ReadMatrix(dir / "dare_Q.txt"), R = ReadMatrix(dir / "dare_R.txt");
  const Eigen::MatrixXd P_c = ReadMatrix(dir / "dare_P_cpp.txt"), P_o = ReadMatrix(dir / "dare_P_oct.txt");
  PrintLine("DARE 12 states (SolveDare / dare)", cpp.at("dare"), oct.at("dare"),
            Format("residual C++ %.1e Octave %.1e, |P_O - P_C|/|P_C| %.1e", design::DareResidual(A, B, Q, R, P_c),
                   design::DareResidual(A, B, Q, R, P_o), (P_o - P_c).norm() / P_c.norm()));
  const Eigen::MatrixXd K_c = ReadMatrix(dir / "place_K_cpp.txt"), K_o = ReadMatrix(dir / "place_K_oct.txt");
  PrintLine("place 12 states (PlacePoles / place)", cpp.at("place"), oct.at("place"),
            Format("pole error C++ %.1e Octave %.1e, |K_O - K_C|/|K_C| %.1e", PoleError(dir, K_c),
                   PoleError(dir, K_o), (K_o - K_c).norm() / K_c.norm()));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc == 3 ? argv[1] : "";
    if (cmd == "export") {
      Export(argv[2]);
    } else if (cmd == "compare") {
      Compare(argv[2]);
    } else {
      throw ToolError(2, "usage: spm_peers export|compare DIR");
    }
  } catch (const ToolError& e) {
    std::cerr << "spm_peers: error: " << e.what() << '\n';
    return e.code;
  } catch (const std::exception& e) {
    std::cerr << "spm_peers: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
