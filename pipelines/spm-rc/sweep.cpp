// The grid sweep of spm-rc ([sweep]): points enumerated in a fixed order (m1 fastest, then m2,
// krc, q_cutoff_hz, scan_hz), each giving exact stability, the small-gain margin, e_max, e_rms
// and the cycles to converge; --shard i/n runs the contiguous block
// [floor(P i / n), floor(P (i+1) / n)) of the P points, and `merge` concatenates the blocks.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>
#include <utility>

#include "rc_stage.h"
#include "spm/design/repetitive/rc_sweep.h"
#include "spm/design/repetitive/scan_reference.h"
#include "spm/pipeline/output.h"
#include "spm/pipeline/run_manifest.h"
#include "spm/pipeline/progress.h"
#include "spm/pipeline/text.h"
#include "spm/sim/parallel.h"

namespace spm::rc_stage {

namespace {

using pipeline::Json;

struct GridPoint {
  double scan_hz, q_cutoff_hz, krc;
  int m2, m1;
};

GridPoint PointAt(const SweepSpec& s, long i) {
  GridPoint p{};
  p.m1 = s.m1[i % static_cast<long>(s.m1.size())];
  i /= static_cast<long>(s.m1.size());
  p.m2 = s.m2[i % static_cast<long>(s.m2.size())];
  i /= static_cast<long>(s.m2.size());
  p.krc = s.krc[i % static_cast<long>(s.krc.size())];
  i /= static_cast<long>(s.krc.size());
  p.q_cutoff_hz = s.q_cutoff_hz[i % static_cast<long>(s.q_cutoff_hz.size())];
  i /= static_cast<long>(s.q_cutoff_hz.size());
  p.scan_hz = s.scan_hz[i];
  return p;
}

std::string G17(double v) {
  if (std::isnan(v)) return "nan";
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ls(line);
  std::string cell;
  while (std::getline(ls, cell, ',')) f.push_back(cell);
  return f;
}

/// The columns of sweep.csv that SweepSummary reads, located by name in its header line.
/// Throws InputError("missing column", where, NAME) for the first one absent.
struct SweepCsvColumns {
  size_t index, scan_hz, q_cutoff_hz, krc, m2, m1, exact_stable, diverged, e_max_pct, e_rms_pct;

  SweepCsvColumns(const std::string& header_line, std::string where)
      : names_(SplitCsvLine(header_line)), where_(std::move(where)) {
    index = Find("index");
    scan_hz = Find("scan_hz");
    q_cutoff_hz = Find("q_cutoff_hz");
    krc = Find("krc");
    m2 = Find("m2");
    m1 = Find("m1");
    exact_stable = Find("exact_stable");
    diverged = Find("diverged");
    e_max_pct = Find("e_max_pct");
    e_rms_pct = Find("e_rms_pct");
  }
  /// Number of columns of the header (every row has as many fields).
  size_t Size() const { return names_.size(); }

 private:
  size_t Find(const std::string& name) const {
    const auto it = std::find(names_.begin(), names_.end(), name);
    if (it == names_.end()) throw InputError("missing column", where_, name);
    return static_cast<size_t>(it - names_.begin());
  }
  std::vector<std::string> names_;
  std::string where_;
};

}  // namespace

ShardSpec ParseShard(const std::string& text) {
  ShardSpec s;
  const auto slash = text.find('/');
  const auto bad = [&] {
    return InputError("Violated constraint: shard spec i/n with integers 0 <= i < n", "--shard", text);
  };
  if (slash == std::string::npos) throw bad();
  char* end = nullptr;
  const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
  if (a.empty() || b.empty()) throw bad();
  const long i = std::strtol(a.c_str(), &end, 10);
  if (*end != '\0') throw bad();
  const long n = std::strtol(b.c_str(), &end, 10);
  if (*end != '\0') throw bad();
  if (!(n >= 1 && n <= 1000000 && i >= 0 && i < n)) throw bad();
  s.index = static_cast<int>(i);
  s.count = static_cast<int>(n);
  return s;
}

std::string SweepCsvHeader() {
  return "index,scan_hz,q_cutoff_hz,krc,m2,m1,exact_stable,spectral_radius,small_gain_margin,diverged,e_max_pct,"
         "e_rms_pct,cycles_to_converge\n";
}

void ValidateSweep(const StageInputs& in) {
  const SweepSpec& s = in.sweep;
  const double ts = in.plant.sample_time_s;
  const auto& cfg = in.config;
  for (double f : s.scan_hz) {
    int n = 0;
    try {
      n = design::SamplesPerPeriod(f, ts);
    } catch (const InputError& e) {
      throw e.WithWhere(cfg.Where("sweep.scan_hz"));
    }
    for (int m1 : s.m1) {
      for (int m2 : s.m2) design::RequireLeadsWithinPeriod(m1, m2, n, cfg.Where("sweep.m1"), fmt::format(" at scan_hz = {}", f));
    }
  }
  for (double fc : s.q_cutoff_hz) {
    Require(fc < 0.5 / ts, cfg.Where("sweep.q_cutoff_hz"), fc, fmt::format("q_cutoff_hz < Nyquist = {} Hz", 0.5 / ts));
  }
}

std::string RunSweepRows(const StageInputs& in, const sim::StateSpace& gp, const ShardSpec& shard, int threads,
                         bool quiet) {
  const SweepSpec& s = in.sweep;
  const long total = s.Points();
  const long begin = total * shard.index / shard.count;
  const long end = total * (shard.index + 1) / shard.count;
  const double ts = in.plant.sample_time_s;
  design::RcStabilityOptions stab = in.stability;
  stab.compute_radius = s.spectral_radius;
  const design::RcGridContext ctx =
      design::MakeRcGridContext(gp, in.pid, in.analysis.grid_points, stab,
                                s.error_periods, s.divergence_factor, s.converge_tolerance);
  std::map<double, Eigen::VectorXd> refs;
  for (double f : s.scan_hz) {
    if (!refs.count(f)) {
      refs[f] = design::PrefilteredTriangle(in.tracking.amplitude_um / in.plant.sensor_um_per_v, f, ts, s.periods,
                                            in.tracking.prefilter_cutoff_hz);
    }
  }
  const long count = std::max(0L, end - begin);
  std::vector<std::string> rows(static_cast<size_t>(count));
  pipeline::Progress progress("spm-rc", "sweep", count, quiet);
  std::mutex mu;
  std::atomic<long> done{0};
  auto options_at = [&](const GridPoint& p) {
    design::RcOptions rc;
    rc.krc = p.krc;
    rc.m1 = p.m1;
    rc.m2 = p.m2;
    rc.q_cutoff_hz = p.q_cutoff_hz;
    return rc;
  };
  auto store = [&](long j, const GridPoint& p, const design::RcGridPointResult& g) {
    const design::RcStability& st = g.stability;
    const design::RcSweepResult& res = g.simulation;
    rows[static_cast<size_t>(j)] =
        fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", begin + j, G17(p.scan_hz), G17(p.q_cutoff_hz),
                    G17(p.krc), p.m2, p.m1, st.stable ? 1 : 0, G17(st.spectral_radius), G17(g.small_gain_margin),
                    res.diverged ? 1 : 0, G17(res.e_max_pct), G17(res.e_rms_pct), g.cycles_to_converge);
    const long d = ++done;
    std::lock_guard<std::mutex> lock(mu);
    progress.Update(d);
  };
  // Points 2q and 2q + 1 of the block together (design::EvaluateRcGridPointPair, the same
  // results as one by one) when both exist and share the scan rate.
  sim::ParallelFor((count + 1) / 2, threads, [&](long q) {
    const long j = 2 * q;
    const GridPoint p = PointAt(s, begin + j);
    const int n = design::SamplesPerPeriod(p.scan_hz, ts);
    const Eigen::VectorXd& r = refs.at(p.scan_hz);
    if (j + 1 < count && PointAt(s, begin + j + 1).scan_hz == p.scan_hz) {
      const GridPoint p1 = PointAt(s, begin + j + 1);
      const auto g = design::EvaluateRcGridPointPair(ctx, options_at(p), options_at(p1), n, r);
      store(j, p, g[0]);
      store(j + 1, p1, g[1]);
      return;
    }
    store(j, p, design::EvaluateRcGridPoint(ctx, options_at(p), n, r));
    if (j + 1 < count) {
      const GridPoint p1 = PointAt(s, begin + j + 1);
      store(j + 1, p1, design::EvaluateRcGridPoint(ctx, options_at(p1), design::SamplesPerPeriod(p1.scan_hz, ts),
                                                   refs.at(p1.scan_hz)));
    }
  });
  if (count > 0) progress.Finish();
  std::string csv = SweepCsvHeader();
  for (const auto& r : rows) csv += r;
  return csv;
}

Json SweepSummary(const std::string& csv) {
  std::istringstream is(csv);
  std::string line;
  std::getline(is, line);
  const SweepCsvColumns col(line, "sweep.csv header");
  long points = 0, stable = 0, diverged = 0;
  std::vector<design::GridPointOutcome> outcomes;
  std::vector<std::vector<std::string>> rows;
  while (std::getline(is, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f = SplitCsvLine(line);
    if (f.size() != col.Size()) throw InputError("malformed sweep row", "sweep.csv", line);
    ++points;
    design::GridPointOutcome o;
    o.exact_stable = f[col.exact_stable] == "1";
    o.diverged = f[col.diverged] == "1";
    o.e_max_pct = std::strtod(f[col.e_max_pct].c_str(), nullptr);
    stable += o.exact_stable ? 1 : 0;
    diverged += o.diverged ? 1 : 0;
    outcomes.push_back(o);
    rows.push_back(std::move(f));
  }
  const long best_row = design::BestStableGridPoint(outcomes);
  Json best = nullptr;
  if (best_row >= 0) {
    const std::vector<std::string>& f = rows[static_cast<size_t>(best_row)];
    best = Json::object();
    best["index"] = std::strtol(f[col.index].c_str(), nullptr, 10);
    best["scan_hz"] = std::strtod(f[col.scan_hz].c_str(), nullptr);
    best["q_cutoff_hz"] = std::strtod(f[col.q_cutoff_hz].c_str(), nullptr);
    best["krc"] = std::strtod(f[col.krc].c_str(), nullptr);
    best["m2"] = std::strtol(f[col.m2].c_str(), nullptr, 10);
    best["m1"] = std::strtol(f[col.m1].c_str(), nullptr, 10);
    best["e_max_pct"] = outcomes[static_cast<size_t>(best_row)].e_max_pct;
    best["e_rms_pct"] = std::strtod(f[col.e_rms_pct].c_str(), nullptr);
  }
  Json j = Json::object();
  j["enabled"] = true;
  j["points"] = points;
  j["csv"] = "sweep.csv";
  j["exact_stable_points"] = stable;
  j["diverged_points"] = diverged;
  j["best_stable"] = best;
  return j;
}

void RunMerge(const pipeline::CommonOptions& options, const std::vector<std::string>& shard_dirs) {
  Require(!shard_dirs.empty(), "spm-rc merge SHARD_DIR", 0, "at least one shard folder");
  Require(!options.out_dir.empty(), "--out", "", "an output folder");
  std::vector<std::pair<int, std::string>> bodies;
  Json first_config;
  int count = -1;
  long grid_points = -1;
  for (const auto& dir : shard_dirs) {
    pipeline::VerifyRunFolder(dir);  // the shard's sweep.csv is the one its results.json lists
    const std::string path = (std::filesystem::path(dir) / "results.json").string();
    std::ifstream f(path);
    if (!f) throw InputError("cannot read shard results", path, "missing");
    Json j;
    try {
      j = Json::parse(f);
    } catch (const std::exception&) {
      throw InputError("malformed shard results", path, "not JSON");
    }
    if (!j.contains("shard") || !j["shard"].contains("index") || !j["shard"].contains("count")) {
      throw InputError("not a shard run (no \"shard\" object)", path, "missing");
    }
    const int idx = j["shard"]["index"].get<int>(), n = j["shard"]["count"].get<int>();
    if (count < 0) {
      count = n;
      first_config = j["config"];
      grid_points = j["shard"]["grid_points"].get<long>();
    } else {
      if (n != count) throw InputError("shards of different splits", path, fmt::format("count {} vs {}", n, count));
      if (j["config"] != first_config) throw InputError("shards of different configs", path, "config differs");
    }
    for (const auto& b : bodies) {
      if (b.first == idx) throw InputError("shard given twice", path, fmt::format("{}/{}", idx, n));
    }
    const std::string csv_path = (std::filesystem::path(dir) / "sweep.csv").string();
    std::ifstream c(csv_path, std::ios::binary);
    if (!c) throw InputError("cannot read shard CSV", csv_path, "missing");
    std::string text((std::istreambuf_iterator<char>(c)), std::istreambuf_iterator<char>());
    const std::string header = SweepCsvHeader();
    static_cast<void>(SweepCsvColumns(text.substr(0, text.find('\n')), csv_path + " header"));  // names a missing column
    if (text.compare(0, header.size(), header) != 0) throw InputError("malformed shard CSV header", csv_path, "header");
    bodies.emplace_back(idx, text.substr(header.size()));
  }
  if (static_cast<int>(bodies.size()) != count) {
    throw InputError("missing shards", "spm-rc merge SHARD_DIR", fmt::format("{} of {}", bodies.size(), count));
  }
  std::sort(bodies.begin(), bodies.end());
  std::string csv = SweepCsvHeader();
  for (const auto& b : bodies) csv += b.second;
  Json sweep = SweepSummary(csv);
  if (sweep["points"].get<long>() != grid_points) {
    throw InputError("merged points differ from the grid", "spm-rc merge", fmt::format("{} vs {}", sweep["points"].get<long>(), grid_points));
  }
  pipeline::OutputDir out(options.out_dir);
  Json results = pipeline::StartResults("spm-rc merge", first_config);
  results["merged_shards"] = count;
  results["sweep"] = sweep;
  out.AddFile("sweep.csv", csv);
  out.Commit(results);
}

}  // namespace spm::rc_stage
