// Figures: a gnuplot script per figure from the CSV figure data, run through popen, the PNG
// written to a temporary name and renamed into place.
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include "report.h"

namespace spm::report {

namespace {

std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

// Shell single-quoting.
std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

// Header names of a CSV and whether it has a data row; error text when unreadable.
struct CsvInfo {
  std::vector<std::string> header;
  bool has_data = false;
  std::string error;
};

CsvInfo ReadCsvHeader(const std::filesystem::path& path, const std::string& rel) {
  CsvInfo info;
  std::ifstream in(path);
  if (!in) {
    info.error = fmt::format("no figure data {}", rel);
    return info;
  }
  std::string line;
  if (!std::getline(in, line)) {
    info.error = fmt::format("{} is empty", rel);
    return info;
  }
  std::istringstream is(line);
  for (std::string name; std::getline(is, name, ',');) {
    while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
    while (!name.empty() && name.front() == ' ') name.erase(0, 1);
    if (name.size() >= 2 && name.front() == '"' && name.back() == '"') name = name.substr(1, name.size() - 2);
    info.header.push_back(name);
  }
  std::string row;
  while (std::getline(in, row)) {
    if (!row.empty() && row != "\r") {
      info.has_data = true;
      break;
    }
  }
  return info;
}

int ColumnIndex(const CsvInfo& info, const std::string& name) {
  for (size_t i = 0; i < info.header.size(); ++i) {
    if (info.header[i] == name) return static_cast<int>(i) + 1;
  }
  return 0;
}

// "plot ..." of one panel; throws std::runtime_error with a message when data is missing.
std::string PlotCommand(const std::vector<SeriesSpec>& series, const FigureSpec& fig,
                        const std::filesystem::path& results_dir) {
  std::vector<std::string> parts;
  for (const auto& s : series) {
    const std::string rel = s.csv.empty() ? fig.csv : s.csv;
    const auto path = results_dir / rel;
    const CsvInfo info = ReadCsvHeader(path, rel);
    if (!info.error.empty()) throw std::runtime_error(info.error);
    if (!info.has_data) throw std::runtime_error(fmt::format("{} has no data rows", rel));
    const int xi = ColumnIndex(info, s.x), yi = ColumnIndex(info, s.y);
    if (!xi) throw std::runtime_error(fmt::format("{} has no column {}", rel, s.x));
    if (!yi) throw std::runtime_error(fmt::format("{} has no column {}", rel, s.y));
    auto col = [](int i, double scale) {
      return scale == 1.0 ? fmt::format("{}", i) : fmt::format("(${}*{:.17g})", i, scale);
    };
    const char* style = s.style == SeriesStyle::kPoints        ? "points pt 7 ps 0.6"
                        : s.style == SeriesStyle::kLinespoints ? "linespoints lw 2 pt 7 ps 0.6"
                                                               : "lines lw 2";
    parts.push_back(fmt::format("{} skip 1 using {}:{} with {} title {}", Quote(std::filesystem::absolute(path).string()),
                                col(xi, s.x_scale), col(yi, s.y_scale), style,
                                s.title.empty() ? std::string("\"\"") : Quote(s.title)));
  }
  return "plot " + fmt::format("{}", fmt::join(parts, ", \\\n     ")) + "\n";
}

}  // namespace

Gnuplot DetectGnuplot(const std::string& command) {
  Gnuplot g;
  g.command = command;
  const std::string cmd = command + " -e 'set terminal' 2>&1 </dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    g.message = "cannot start gnuplot";
    return g;
  }
  std::string out;
  char buf[4096];
  while (size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int status = ::pclose(p);
  if (status == -1 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    g.message = fmt::format("gnuplot not found or not working (`{}`); install gnuplot-nox", command);
    return g;
  }
  auto listed = [&](const std::string& term) {
    std::istringstream is(out);
    for (std::string line; std::getline(is, line);) {
      std::istringstream ls(line);
      std::string first;
      ls >> first;
      if (first == term) return true;
    }
    return false;
  };
  if (listed("pngcairo")) g.terminal = "pngcairo";
  else if (listed("png")) g.terminal = "png";
  else {
    g.message = "gnuplot has neither the pngcairo nor the png terminal";
    return g;
  }
  g.available = true;
  return g;
}

std::string GnuplotScript(const FigureSpec& fig, const std::filesystem::path& results_dir,
                          const std::string& output, const std::string& terminal) {
  const size_t panels = fig.panels.empty() ? 1 : fig.panels.size();
  const int width = fig.size.size() == 2 ? fig.size[0] : 900;
  const int height = fig.size.size() == 2 ? fig.size[1] : (panels == 1 ? 560 : static_cast<int>(80 + 320 * panels));
  std::string s;
  if (terminal == "pngcairo") {
    s += fmt::format("set terminal pngcairo size {},{} noenhanced font \"Sans,11\" linewidth 1\n", width, height);
  } else {
    s += fmt::format("set terminal png size {},{} noenhanced font \"DejaVuSans,11\"\n", width, height);
  }
  s += "set output " + Quote(output) + "\n";
  s += "set datafile separator \",\"\nset datafile missing \"nan\"\n";
  s += "set grid xtics ytics mxtics lc rgb \"#d0d0d0\"\nset border lw 1\n";
  s += "set key outside right top vertical box opaque\n";
  s += "set lmargin 12\n";  // fixed, so that stacked panels align; the right margin fits the key
  s += "set offsets 0, 0, graph 0.04, graph 0.04\n";  // curves off the top and bottom border
  if (fig.logx) s += "set logscale x\nset format x \"%g\"\n";
  s += "set autoscale xfix\n";  // the x range of the data, no empty decade
  if (panels == 1) {
    if (!fig.title.empty()) s += "set title " + Quote(fig.title) + "\n";
    s += "set xlabel " + Quote(fig.xlabel) + "\n";
    const bool one_panel = !fig.panels.empty();
    s += "set ylabel " + Quote(one_panel ? fig.panels[0].ylabel : fig.ylabel) + "\n";
    if (one_panel ? fig.panels[0].logy : fig.logy) s += "set logscale y\nset format y \"%g\"\n";
    s += PlotCommand(one_panel ? fig.panels[0].series : fig.series, fig, results_dir);
  } else {
    s += fmt::format("set multiplot layout {},1 title {}\n", panels, Quote(fig.title));
    for (size_t i = 0; i < panels; ++i) {
      const auto& p = fig.panels[i];
      s += "set ylabel " + Quote(p.ylabel) + "\n";
      s += p.logy ? "set logscale y\nset format y \"%g\"\n" : "unset logscale y\nset format y \"% h\"\n";
      s += i + 1 == panels ? "set xlabel " + Quote(fig.xlabel) + "\n" : "unset xlabel\n";
      s += PlotCommand(p.series, fig, results_dir);
    }
    s += "unset multiplot\n";
  }
  s += "unset output\n";
  return s;
}

FigureResult DrawFigure(const FigureSpec& fig, const std::filesystem::path& results_dir,
                        const std::filesystem::path& png_path, const Gnuplot& gnuplot) {
  FigureResult r;
  if (!gnuplot.available) {
    r.message = gnuplot.message;
    return r;
  }
  const std::string tmp = fmt::format("{}.tmp.{}.png", png_path.string(), ::getpid());
  const std::string log = fmt::format("{}.log.{}", png_path.string(), ::getpid());
  std::string script;
  try {
    script = GnuplotScript(fig, results_dir, tmp, gnuplot.terminal);
  } catch (const std::runtime_error& e) {
    r.message = e.what();
    return r;
  }
  std::error_code ec;
  std::filesystem::create_directories(png_path.parent_path(), ec);
  const std::string cmd = fmt::format("{} >{} 2>&1", gnuplot.command, ShellQuote(log));
  FILE* p = ::popen(cmd.c_str(), "w");
  if (!p) {
    r.message = "cannot start gnuplot";
    return r;
  }
  std::fwrite(script.data(), 1, script.size(), p);
  const int status = ::pclose(p);
  std::string log_text;
  {
    std::ifstream in(log);
    std::stringstream ss;
    ss << in.rdbuf();
    log_text = ss.str();
  }
  std::filesystem::remove(log, ec);
  auto first_line = [](const std::string& text) {
    std::istringstream is(text);
    std::string line, out;
    while (std::getline(is, line)) {
      if (line.find_first_not_of(" ^") != std::string::npos) out = line;
      if (line.find("error") != std::string::npos || line.find("warning") != std::string::npos) return line;
    }
    return out;
  };
  const bool exited_ok = status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  const bool written = std::filesystem::is_regular_file(tmp, ec) && std::filesystem::file_size(tmp, ec) > 0;
  if (!exited_ok || !written) {
    std::filesystem::remove(tmp, ec);
    r.message = fmt::format("gnuplot failed: {}", log_text.empty() ? std::string("no output") : first_line(log_text));
    return r;
  }
  std::filesystem::rename(tmp, png_path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    r.message = "cannot rename the figure into place: " + ec.message();
    return r;
  }
  r.ok = true;
  if (!log_text.empty()) r.message = "gnuplot: " + first_line(log_text);
  return r;
}

}  // namespace spm::report
