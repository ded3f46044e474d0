# Braker & Pao: identified AFM X-Y stage, pole placement with delay, inverse LQR and constrained-LQR
# setpoint tracking (Table I), as a pipeline of three stages (issue 15, part 4), each stage's
# results.json feeding the next:
#   1. spm-lqr experiment   surrogate calibration and the swept-sine experiment   -> experiment/
#   2. spm-ident            ERA + refinement on experiment/frf.csv (ident.toml)    -> ident/
#   3. spm-lqr design       the designs on ident/ model_g1, the experiment columns on the truth of
#                           experiment/ (and its calibration for the surrogate table) -> afm_clqr/
# The numbers of 3 equal those of the one-shot `spm-lqr run` bit for bit
# (tests/pipelines/test_spm_lqr_stages.cpp). A second design run bounds the first input step of
# each move too (clqr.slew_from_previous_input, issue 13 part 6: (28e) as printed leaves it free)
# into first_step_bounded/. Paths are handed on absolute ($(abspath)), so RESULTS may be anywhere.
AFM_CLQR := $(RESULTS)/afm_clqr
AFM_CLQR_ABS := $(abspath $(AFM_CLQR))
AFM_CLQR_DESIGN_SET := --set ident.model_file=$(AFM_CLQR_ABS)/ident/results.json \
  --set truth.model_file=$(AFM_CLQR_ABS)/experiment/results.json \
  --set ident.frf_file=$(AFM_CLQR_ABS)/experiment/frf.csv
STUDY_TARGETS += $(AFM_CLQR)/results.json $(AFM_CLQR)/first_step_bounded/results.json
$(AFM_CLQR)/experiment/results.json: studies/afm_clqr/lqr.toml $(BIN)/spm-lqr
	$(call run_stage,afm_clqr/experiment,spm-lqr experiment,$<)
$(AFM_CLQR)/ident/results.json: studies/afm_clqr/ident.toml $(AFM_CLQR)/experiment/results.json $(BIN)/spm-ident
	$(call run_stage,afm_clqr/ident,spm-ident,$<,--set frf.file=$(AFM_CLQR_ABS)/experiment/frf.csv)
$(AFM_CLQR)/results.json: studies/afm_clqr/lqr.toml $(AFM_CLQR)/experiment/results.json $(AFM_CLQR)/ident/results.json $(BIN)/spm-lqr
	$(call run_stage,afm_clqr,spm-lqr design,$<,$(AFM_CLQR_DESIGN_SET))
$(AFM_CLQR)/first_step_bounded/results.json: studies/afm_clqr/lqr.toml $(AFM_CLQR)/experiment/results.json $(AFM_CLQR)/ident/results.json $(BIN)/spm-lqr
	$(call run_stage,afm_clqr/first_step_bounded,spm-lqr design,$<,$(AFM_CLQR_DESIGN_SET) --set clqr.slew_from_previous_input=true)
.PHONY: study-afm_clqr
study-afm_clqr: $(AFM_CLQR)/results.json $(AFM_CLQR)/first_step_bounded/results.json
