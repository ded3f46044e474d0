# Real measured z-axis FRF (data/real/) identified by ERA + refinement.
STUDY_TARGETS += $(RESULTS)/afm_z_frf/results.json
$(RESULTS)/afm_z_frf/results.json: studies/afm_z_frf/ident.toml data/real/afm_z_axis_frf_long.csv $(BIN)/spm-ident
	$(call run_stage,afm_z_frf,spm-ident,$<)
.PHONY: study-afm_z_frf
study-afm_z_frf: $(RESULTS)/afm_z_frf/results.json
