# Real measured z-axis FRF (../shared/data/real) identified by ERA + refinement.
STUDY_TARGETS += $(RESULTS)/afm_z_frf/results.json
$(RESULTS)/afm_z_frf/results.json: studies/afm_z_frf/ident.toml $(BIN)/spm-ident
	$(call run_stage,afm_z_frf,spm-ident,$<)
.PHONY: study-afm_z_frf
study-afm_z_frf: $(RESULTS)/afm_z_frf/results.json
