// spm-report: reports/<study>.md, reports/<study>/<figure>.png and reports/index.md from the
// results of the studies and their studies/<study>/report.toml (README.md in this folder).
// Options differ from the common ones (--config/--set/--threads): the inputs are whole folders.
#include "report.h"
#include "spm/pipeline/stage.h"

int main(int argc, char** argv) {
  CLI::App app{"spm-report: tables beside the papers' values, trend verdicts and figures from the studies' results",
               "spm-report"};
  spm::report::RunOptions o;
  app.add_option("--results", o.results_dir, "results folder, one subfolder per study (default: results)");
  app.add_option("--studies", o.studies_dir, "studies folder; studies with a report.toml are reported (default: studies)");
  app.add_option("--out", o.out_dir, "reports folder: <study>.md, <study>/<figure>.png, index.md (default: reports)");
  app.add_option("--study", o.only, "report only this study (repeatable; default: every study with a report.toml)")
      ->take_all()->allow_extra_args(false);
  app.add_flag("--check", o.check,
               "write nothing: regenerate the tables and compare every number with the committed "
               "<out>/<study>.md (1e-9 relative); exit 1 on a difference");
  app.add_flag("--quiet", o.quiet, "no progress output on stderr (warnings and errors still)");
  bool no_figures = false;
  app.add_flag("--no-figures", no_figures, "do not run gnuplot (keep existing PNGs)");
  app.add_option("--gnuplot", o.gnuplot, "gnuplot command (default: gnuplot)");
  app.add_flag("--allow-dirty", o.allow_dirty,
               "write reports although the results (or spm-report) come from a tree with uncommitted "
               "changes; each report then says so at its top (default: refuse, exit 2)");
  return spm::pipeline::RunStage("spm-report", app, argc, argv, [&] {
    o.figures = !no_figures;
    spm::report::RunReports(o);
  });
}
