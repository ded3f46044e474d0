# Smoke study: STM models of Zou & Devasia eqs. (26)-(27) realized, poles/zeros/Bode.
STUDY_TARGETS += $(RESULTS)/stm_model/results.json
$(RESULTS)/stm_model/results.json: studies/stm_model/model.toml $(BIN)/spm-preview
	$(call run_stage,stm_model,spm-preview model,$<)
.PHONY: study-stm_model
study-stm_model: $(RESULTS)/stm_model/results.json
