# Fuzz targets of the input readers (issue "Reliability", part 2; tests/fuzz/README.md).
# SPM_FUZZ=ON (clang): fuzz_<name> executables with the libFuzzer driver, run by `make fuzz`.
# Otherwise: fuzz_<name>_replay executables that feed the committed corpus
# (tests/fuzz/corpus/<name>/: seeds and every crasher found) through the same code, as ctests.
set(SPM_FUZZ_TARGETS frf_csv frf_mat config model_json)
foreach(name ${SPM_FUZZ_TARGETS})
  if(SPM_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(target fuzz_${name})
  else()
    add_executable(fuzz_${name}_replay fuzz_${name}.cpp replay_main.cpp)
    set(target fuzz_${name}_replay)
    add_test(NAME fuzz_corpus_${name} COMMAND ${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  endif()
  target_link_libraries(${target} PRIVATE spm_pipeline spm_ident spm_sim)
endforeach()
