# Real data only: the measured grating image scanned by the z loop of the model spm-ident
# identified from the measured z-axis FRF (afm_z_frf), by the three methods, 2.5-100 Hz lines
# (zscan/); and spm-rc on the same model (rc/): the PID designed for a phase-margin target, its
# margins on the model and on the measured FRF points, the exported PID + RC controllers.
STUDY_TARGETS += $(RESULTS)/afm_z_grating/zscan/results.json $(RESULTS)/afm_z_grating/rc/results.json
$(RESULTS)/afm_z_grating/zscan/results.json: studies/afm_z_grating/zscan.toml data/real/afm_grating_256.csv \
  $(RESULTS)/afm_z_frf/results.json $(BIN)/spm-image
	$(call run_stage,afm_z_grating/zscan,spm-image zscan,$<)
$(RESULTS)/afm_z_grating/rc/results.json: studies/afm_z_grating/rc.toml data/real/afm_z_axis_frf_long.csv \
  $(RESULTS)/afm_z_frf/results.json $(BIN)/spm-rc
	$(call run_stage,afm_z_grating/rc,spm-rc,$<)
.PHONY: study-afm_z_grating
study-afm_z_grating: $(RESULTS)/afm_z_grating/zscan/results.json $(RESULTS)/afm_z_grating/rc/results.json
