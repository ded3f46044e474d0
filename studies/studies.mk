# Study targets: each study folder contributes a studies/<name>/study.mk that appends its
# result files to STUDY_TARGETS. Included by the top-level Makefile.
STUDY_TARGETS :=

# $(call run_stage,<study>,<stage and subcommand>,<config>[,<extra arguments>]): runs a stage into
# $(RESULTS)/<study> and prints one line with its time.
define run_stage
@start=$$(date +%s%N); $(BIN)/$(2) --config $(3) $(4) --out $(RESULTS)/$(1) --quiet && \
  echo "study $(1): $(2) $$(( ($$(date +%s%N) - start) / 1000000 )) ms"
endef

-include $(wildcard studies/*/*.mk)

studies: $(STUDY_TARGETS)

# reports/<study>.md, reports/<study>/*.png and reports/index.md from the results of every study
# with a studies/<study>/report.toml (pipelines/spm-report/README.md); one line with its time.
# A file target (reports/index.md is rewritten on every run), so a second `make reports` with no
# newer results, report.toml or spm-report does nothing.
# Reports name the revision they were made from and must name a clean one: spm-report refuses
# results made from uncommitted changes (commit, then `make clean-results reproduce`);
# `make reports ALLOW_DIRTY=1` writes them anyway with a warning at the top of each.
REPORT_SPECS := $(wildcard studies/*/report.toml)
reports: reports/index.md
reports/index.md: $(STUDY_TARGETS) $(REPORT_SPECS) $(BIN)/spm-report
	@start=$$(date +%s%N); $(BIN)/spm-report --results $(RESULTS) --studies studies --out reports --quiet \
	  $(if $(ALLOW_DIRTY),--allow-dirty) && \
	  touch reports/index.md && \
	  echo "reports: spm-report $$(( ($$(date +%s%N) - start) / 1000000 )) ms"

# Regenerates the tables of every report in memory (after the studies) and fails when a number
# differs from the committed reports/<study>.md beyond 1e-9 relative (figures excluded).
.PHONY: check-reports
check-reports: $(STUDY_TARGETS) $(BIN)/spm-report
	@start=$$(date +%s%N); $(BIN)/spm-report --results $(RESULTS) --studies studies --out reports --check --quiet && \
	  echo "check-reports: spm-report --check $$(( ($$(date +%s%N) - start) / 1000000 )) ms"
