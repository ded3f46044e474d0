# Study targets: each study folder contributes a studies/<name>/study.mk that appends its
# result files to STUDY_TARGETS. Included by the top-level Makefile.
STUDY_TARGETS :=

# $(call run_stage,<study>,<stage and subcommand>,<config>): runs a stage into
# $(RESULTS)/<study> and prints one line with its time.
define run_stage
@start=$$(date +%s%N); $(BIN)/$(2) --config $(3) --out $(RESULTS)/$(1) --quiet && \
  echo "study $(1): $(2) $$(( ($$(date +%s%N) - start) / 1000000 )) ms"
endef

-include $(wildcard studies/*/study.mk)

studies: $(STUDY_TARGETS)

reports: $(STUDY_TARGETS)
	@if [ -x $(BIN)/spm-report ]; then $(BIN)/spm-report --results $(RESULTS) --studies studies --out reports; fi
