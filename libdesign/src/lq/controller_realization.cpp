#include "spm/design/lq/controller_realization.h"

#include "spm/sim/errors.h"
#include "spm/sim/interconnect.h"

namespace spm::design {

sim::StateSpace TrackingLawToStateSpace(const TrackingController& controller) {
  const sim::StateSpace& g1 = controller.g1;
  sim::Validate(g1, "TrackingLawToStateSpace(G_1)");
  Require(g1.IsDiscrete() && g1.NumInputs() == 1 && g1.NumOutputs() == 1, "TrackingLawToStateSpace(G_1)",
          g1.ts_s, "discrete SISO model");
  const int ns = g1.NumStates(), nd = g1.input_delay_samples, n = ns + nd + 1;
  Require(controller.L1.size() == ns, "TrackingLawToStateSpace(L1)", controller.L1.size(), "n_s entries");
  Require(controller.gain.K.size() == ns + nd, "TrackingLawToStateSpace(K)", controller.gain.K.size(),
          "n_s + n_d entries");
  enum { kR = 0, kY = 1, kUff = 2 };
  sim::StateSpace law;
  law.ts_s = g1.ts_s;
  // Output (35): u = C_c z + D_c w.
  law.C = Eigen::MatrixXd::Zero(1, n);
  law.C.leftCols(ns + nd) = -controller.gain.K;
  law.C(0, n - 1) = -controller.gain.k_i;
  law.D = Eigen::MatrixXd::Zero(1, 3);
  law.D(0, kUff) = 1.0;
  law.A = Eigen::MatrixXd::Zero(n, n);
  law.B = Eigen::MatrixXd::Zero(n, 3);
  // Estimator (19): the delayed input is the oldest register entry, or u itself without delay.
  law.A.topLeftCorner(ns, ns) = g1.A - controller.L1 * g1.C;
  law.B.block(0, kY, ns, 1) = controller.L1;
  if (nd > 0) {
    law.A.block(0, ns, ns, 1) = g1.B;
    for (int i = 0; i + 1 < nd; ++i) law.A(ns + i, ns + i + 1) = 1.0;  // shift (20)
  }
  // The row that receives u: the newest register entry, or the plant-state rows when n_d = 0.
  if (nd > 0) {
    law.A.row(ns + nd - 1) += law.C;
    law.B.row(ns + nd - 1) += law.D;
  } else {
    law.A.topRows(ns) += g1.B * law.C;
    law.B.topRows(ns) += g1.B * law.D;
  }
  // Integrator (8).
  law.A(n - 1, n - 1) = 1.0;
  law.B(n - 1, kR) = -1.0;
  law.B(n - 1, kY) = 1.0;
  return law;
}

sim::StateSpace LinearTrackingLawToStateSpace(const TrackingController& controller) {
  const sim::StateSpace full = TrackingLawToStateSpace(controller);
  const SteadyState unit = SteadyStateOf(controller.g1, 1.0);
  const double n_ff = unit.u_ss_v + controller.gain.K.dot(unit.xi_ss);
  sim::StateSpace law = full;
  law.B = full.B.leftCols(2);
  law.D = full.D.leftCols(2);
  law.B.col(0) += n_ff * full.B.col(2);
  law.D.col(0) += n_ff * full.D.col(2);
  return law;
}

sim::StateSpace MeasurementFeedbackOf(const TrackingController& controller) {
  const sim::StateSpace full = TrackingLawToStateSpace(controller);
  constexpr int kY = 1;  // the y column of [r; y; u_ff]
  sim::StateSpace k = full;
  k.B = full.B.col(kY);
  k.C = -full.C;
  k.D = -full.D.col(kY);
  return k;
}

sim::StateSpace LoopAtPlantInput(const TrackingController& controller) {
  return sim::Series(controller.g1, MeasurementFeedbackOf(controller));
}

}  // namespace spm::design
