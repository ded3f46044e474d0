# Braker & Pao: identified AFM X-Y stage, pole placement with delay, inverse LQR and constrained-LQR
# setpoint tracking (Table I). One spm-lqr run does the whole pipeline (about 5-10 s); a second run
# bounds the first input step of each move too (clqr.slew_from_previous_input, issue 13 part 6:
# (28e) as printed leaves it free) into first_step_bounded/.
STUDY_TARGETS += $(RESULTS)/afm_clqr/results.json $(RESULTS)/afm_clqr/first_step_bounded/results.json
$(RESULTS)/afm_clqr/results.json: studies/afm_clqr/lqr.toml $(BIN)/spm-lqr
	$(call run_stage,afm_clqr,spm-lqr run,$<)
$(RESULTS)/afm_clqr/first_step_bounded/results.json: studies/afm_clqr/lqr.toml $(BIN)/spm-lqr
	$(call run_stage,afm_clqr/first_step_bounded,spm-lqr run,$<,--set clqr.slew_from_previous_input=true)
.PHONY: study-afm_clqr
study-afm_clqr: $(RESULTS)/afm_clqr/results.json $(RESULTS)/afm_clqr/first_step_bounded/results.json
