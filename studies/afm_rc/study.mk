# Plug-in repetitive control with phase leads on the AFM piezotube (Aridogan, Shan & Leang 2009),
# as a pipeline of three stages (issue 15, part 4), each stage's results feeding the next:
#   1. spm-rc experiment  the swept-sine experiment on the calibrated surrogate of rc.toml [plant]
#                         (frf.csv with coherence, truth_model.json)                    -> experiment/
#   2. spm-ident          ERA + refinement on experiment/frf.csv (ident.toml)           -> ident/
#   3. spm-rc             the PID + RC designed and analysed on ident/ model_g1 (Sec. 4.2: the paper
#                         designs on the 12th-order model fitted to the measured FRF), Tables 1-2,
#                         Figs. 7-10, 12, the grid sweep; the truth rows on the surrogate of [plant]
#                         (truth.surrogate: G(s) behind hysteresis and creep, exact ZOH step); the margins also
#                         on the measured points (plant.frf_file)                        -> rc/
# rc/tracking_trajectories_25hz.csv feeds spm-image afm (Fig. 14, image.mk). The calibration itself
# (about 7 s) reruns into calibration/, so that the report checks that the [plant] written in
# rc.toml is what it returns. Paths are handed on absolute ($(abspath)), so RESULTS may be anywhere.
AFM_RC := $(RESULTS)/afm_rc
AFM_RC_ABS := $(abspath $(AFM_RC))
AFM_RC_DESIGN_SET := --set plant.model_file=$(AFM_RC_ABS)/ident/results.json --set truth.surrogate=true \
  --set plant.frf_file=$(AFM_RC_ABS)/experiment/frf.csv
STUDY_TARGETS += $(AFM_RC)/rc/results.json $(AFM_RC)/ident/results.json $(AFM_RC)/calibration/results.json
$(AFM_RC)/calibration/results.json: studies/afm_rc/rc.toml $(BIN)/spm-rc
	$(call run_stage,afm_rc/calibration,spm-rc calibrate,$<)
$(AFM_RC)/experiment/results.json: studies/afm_rc/rc.toml $(BIN)/spm-rc
	$(call run_stage,afm_rc/experiment,spm-rc experiment,$<)
$(AFM_RC)/ident/results.json: studies/afm_rc/ident.toml $(AFM_RC)/experiment/results.json $(BIN)/spm-ident
	$(call run_stage,afm_rc/ident,spm-ident,$<,--set frf.file=$(AFM_RC_ABS)/experiment/frf.csv)
$(AFM_RC)/rc/results.json: studies/afm_rc/rc.toml $(AFM_RC)/experiment/results.json $(AFM_RC)/ident/results.json $(BIN)/spm-rc
	$(call run_stage,afm_rc/rc,spm-rc,$<,$(AFM_RC_DESIGN_SET))
.PHONY: study-afm_rc
study-afm_rc: $(AFM_RC)/rc/results.json $(AFM_RC)/ident/results.json $(AFM_RC)/calibration/results.json
# The image stage (studies/afm_rc/image.toml, its rule in image.mk) adds itself to study-afm_rc;
# `make study-afm_rc-image` runs it after this rule.
