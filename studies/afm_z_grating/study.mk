# Real data only: the measured grating image scanned by the z loop of the model spm-ident
# identified from the measured z-axis FRF (afm_z_frf), by the three methods, 5-100 Hz lines.
STUDY_TARGETS += $(RESULTS)/afm_z_grating/zscan/results.json
$(RESULTS)/afm_z_grating/zscan/results.json: studies/afm_z_grating/zscan.toml data/real/afm_grating_256.csv \
  $(RESULTS)/afm_z_frf/results.json $(BIN)/spm-image
	$(call run_stage,afm_z_grating/zscan,spm-image zscan,$<)
.PHONY: study-afm_z_grating
study-afm_z_grating: $(RESULTS)/afm_z_grating/zscan/results.json
