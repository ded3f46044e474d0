#pragma once
// The tracked-trajectory CSVs that spm-image reads:
//  - STM (written by spm-preview as trajectories.csv):
//      t_ms,x_des_angstrom,y_des_angstrom,x_<method>_angstrom,y_<method>_angstrom,...
//    one x/y pair per method (dc_gain, optimal_inverse, preview_4ms, preview_0.26ms, ...);
//  - AFM (written by spm-rc as tracking_trajectories_<rate>hz.csv):
//      t_s,x_ref_um,x_<controller>_um,...   (x_pid_um, x_rc_um, x_rc_leads_um)
//    the fast-axis reference and each controller's measured x response, uniformly sampled.
#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

namespace spm::image_stage {

/// A numeric CSV as read: header names and one column of values per name.
struct NumericCsv {
  std::string path;
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;  ///< columns[c][r], same order as header
  std::vector<int> row_lines;                ///< file line of each data row
  int header_line = 0;

  /// "<path> line <header_line>".
  std::string WhereHeader() const;
  /// Index of `name` in the header, -1 when absent.
  int Find(const std::string& name) const;
  /// Column `name` (which must exist) as a vector.
  Eigen::VectorXd Column(const std::string& name) const;
};

/// Reads a CSV of finite numbers with a header row (the first non-empty line; blank lines are
/// skipped). `check_header` runs on the header before any data row is read (it throws for
/// missing or unexpected columns). Throws InputError for an unreadable file, an empty file, an
/// empty or duplicate column name, a row of the wrong length, a value that is not a finite
/// number, `time_column` not strictly increasing and fewer than 2 rows.
NumericCsv ReadNumericCsv(const std::string& path, const std::string& time_column,
                          const std::function<void(const NumericCsv&)>& check_header);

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

/// Reads the STM CSV at `path`. Throws InputError as ReadNumericCsv, and for a missing column
/// (t_ms, x_des_angstrom, y_des_angstrom, the partner of a method's x or y column, no method at
/// all).
TrajectoryFile ReadTrajectoryCsv(const std::string& path);

/// The AFM CSV content: uniform time, the reference and the controllers in file order.
struct AfmTrajectoryFile {
  double sample_time_s = 0;                ///< (t_last - t_0) / (n - 1)
  Eigen::VectorXd t_s;
  Eigen::VectorXd x_ref_um;
  std::vector<std::string> controllers;    ///< <c> of each x_<c>_um column, file order
  std::vector<Eigen::VectorXd> x_um;       ///< measured x per controller
};

/// Reads the AFM CSV at `path`: header t_s, x_ref_um, then only x_<controller>_um columns,
/// which must include every name in `required` (the controllers to image). Throws InputError as
/// ReadNumericCsv, and for a header of another form ("unexpected header"), a missing controller
/// column, or a non-uniform time step (|t_{k+1} - t_k - T_s| > 1e-6 T_s, T_s the mean step).
AfmTrajectoryFile ReadAfmTrajectoryCsv(const std::string& path, const std::vector<std::string>& required);

}  // namespace spm::image_stage
