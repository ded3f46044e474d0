# Preview-based optimal inversion on the STM models (Zou & Devasia 2004): spm-preview analyze, then
# spm-image on its trajectories.csv (Table I).
STUDY_TARGETS += $(RESULTS)/stm_preview/preview/results.json $(RESULTS)/stm_preview/image/results.json
$(RESULTS)/stm_preview/preview/results.json: studies/stm_preview/preview.toml $(BIN)/spm-preview
	$(call run_stage,stm_preview/preview,spm-preview analyze,$<)
$(RESULTS)/stm_preview/image/results.json: studies/stm_preview/image.toml $(RESULTS)/stm_preview/preview/results.json $(BIN)/spm-image
	$(call run_stage,stm_preview/image,spm-image,$<)
.PHONY: study-stm_preview
study-stm_preview: $(RESULTS)/stm_preview/preview/results.json $(RESULTS)/stm_preview/image/results.json
