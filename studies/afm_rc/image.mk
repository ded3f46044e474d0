# Simulated AFM images (Fig. 14) from the 25 Hz tracking trajectories of the rc stage: spm-image afm.
# Kept apart from study.mk (the rc stage's rules); studies/studies.mk includes studies/*/*.mk.
# `make study-afm_rc` makes the images too (a prerequisite added here; study.mk has the rest). The
# trajectory file is handed on absolute, so RESULTS may be anywhere.
STUDY_TARGETS += $(RESULTS)/afm_rc/image/results.json
$(RESULTS)/afm_rc/image/results.json: studies/afm_rc/image.toml $(RESULTS)/afm_rc/rc/results.json $(BIN)/spm-image
	$(call run_stage,afm_rc/image,spm-image afm,$<,--set afm_image.trajectories=$(abspath $(RESULTS))/afm_rc/rc/tracking_trajectories_25hz.csv)
.PHONY: study-afm_rc study-afm_rc-image
study-afm_rc study-afm_rc-image: $(RESULTS)/afm_rc/image/results.json
