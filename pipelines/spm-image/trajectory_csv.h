#pragma once
// The tracked-trajectory CSV that spm-image reads (written by spm-preview as trajectories.csv):
//   t_ms,x_des_angstrom,y_des_angstrom,x_<method>_angstrom,y_<method>_angstrom,...
// one x/y pair per method (dc_gain, optimal_inverse, preview_4ms, preview_0.26ms, ...).
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace spm::image_stage {

/// One method's tracked (actual) trajectory.
struct TrackedTrajectory {
  std::string method;
  Eigen::VectorXd x_angstrom;
  Eigen::VectorXd y_angstrom;
};

/// The CSV content: time, desired trajectory and the methods in file order.
struct TrajectoryFile {
  Eigen::VectorXd t_ms;
  Eigen::VectorXd x_des_angstrom;
  Eigen::VectorXd y_des_angstrom;
  std::vector<TrackedTrajectory> methods;
  std::vector<std::string> ignored_columns;  ///< header names that are none of the above
};

/// Reads the CSV at `path` (shown as `shown_path` in messages). Throws InputError for an
/// unreadable file, a missing column (t_ms, x_des_angstrom, y_des_angstrom, the partner of a
/// method's x or y column, no method at all), a duplicate column, a row of the wrong length, a
/// value that is not a finite number, fewer than 2 rows and t_ms not strictly increasing.
TrajectoryFile ReadTrajectoryCsv(const std::string& path);

}  // namespace spm::image_stage
