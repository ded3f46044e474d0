# Synthetic identification round trip (simulated swept sines on a known 12-state plant).
STUDY_TARGETS += $(RESULTS)/ident_synthetic/results.json
$(RESULTS)/ident_synthetic/results.json: studies/ident_synthetic/ident.toml $(BIN)/spm-ident
	$(call run_stage,ident_synthetic,spm-ident,$<)
.PHONY: study-ident_synthetic
study-ident_synthetic: $(RESULTS)/ident_synthetic/results.json
