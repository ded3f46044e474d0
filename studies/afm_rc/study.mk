# Plug-in repetitive control with phase leads on the AFM piezotube (Aridogan, Shan & Leang 2009):
# spm-rc on the calibrated surrogate (Tables 1-2, Figs. 7-10, 12, the grid sweep) into
# $(RESULTS)/afm_rc/rc/, whose tracking_trajectories_25hz.csv feeds spm-image afm (Fig. 14).
# spm-ident identifies the surrogate back from a simulated FRF (Sec. 4.2, Fig. 6) into ident/.
# The calibration itself (about 3 min) reruns into calibration/, so that the report checks that
# the [plant] written in rc.toml is what it returns.
STUDY_TARGETS += $(RESULTS)/afm_rc/rc/results.json $(RESULTS)/afm_rc/ident/results.json \
  $(RESULTS)/afm_rc/calibration/results.json
$(RESULTS)/afm_rc/calibration/results.json: studies/afm_rc/rc.toml $(BIN)/spm-rc
	$(call run_stage,afm_rc/calibration,spm-rc calibrate,$<)
$(RESULTS)/afm_rc/rc/results.json: studies/afm_rc/rc.toml $(BIN)/spm-rc
	$(call run_stage,afm_rc/rc,spm-rc,$<)
$(RESULTS)/afm_rc/ident/results.json: studies/afm_rc/ident.toml $(BIN)/spm-ident
	$(call run_stage,afm_rc/ident,spm-ident,$<)
.PHONY: study-afm_rc
study-afm_rc: $(RESULTS)/afm_rc/rc/results.json $(RESULTS)/afm_rc/ident/results.json \
  $(RESULTS)/afm_rc/calibration/results.json
# The image stage (studies/afm_rc/image.toml, its rule in image.mk) is added by the images helper;
# `make study-afm_rc-image` runs it after this rule.
