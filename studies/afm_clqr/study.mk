# Braker & Pao: identified AFM X-Y stage, pole placement with delay, inverse LQR and constrained-LQR
# setpoint tracking (Table I). One spm-lqr run does the whole pipeline (about 5-10 s).
STUDY_TARGETS += $(RESULTS)/afm_clqr/results.json
$(RESULTS)/afm_clqr/results.json: studies/afm_clqr/lqr.toml $(BIN)/spm-lqr
	$(call run_stage,afm_clqr,spm-lqr run,$<)
.PHONY: study-afm_clqr
study-afm_clqr: $(RESULTS)/afm_clqr/results.json
