include(GoogleTest)
# tests/common: CompareMatrices and other test helpers.
add_library(spm_test_common INTERFACE)
target_include_directories(spm_test_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_compile_definitions(spm_test_common INTERFACE
  SPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" SPM_DATA_DIR="${CMAKE_SOURCE_DIR}/data"
  SPM_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
target_link_libraries(spm_test_common INTERFACE GTest::gtest GTest::gtest_main Eigen3::Eigen)

# One test executable per file: tests/<suite>[/<method>]/test_<name>.cpp -> test_<suite>_<name>
# (libdesign's tests sit in one folder per method, as the library does).
foreach(suite sim ident design plants pipelines)
  file(GLOB_RECURSE suite_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${suite}/test_*.cpp)
  foreach(src ${suite_sources})
    get_filename_component(name ${src} NAME_WE)
    string(REPLACE "test_" "" name ${name})
    set(target test_${suite}_${name})
    add_executable(${target} ${src})
    # Each suite links only its own library (and what that library uses), so that one library's
    # broken build does not block the others' tests.
    if(suite STREQUAL "sim")
      target_link_libraries(${target} PRIVATE spm_test_common spm_sim)
    elseif(suite STREQUAL "ident")
      target_link_libraries(${target} PRIVATE spm_test_common spm_ident spm_sim)
    elseif(suite STREQUAL "design")
      target_link_libraries(${target} PRIVATE spm_test_common spm_design spm_sim)
    elseif(suite STREQUAL "plants")
      target_link_libraries(${target} PRIVATE spm_test_common spm_plants spm_design spm_sim)
    else()
      target_link_libraries(${target} PRIVATE spm_test_common spm_pipeline spm_plants spm_design spm_ident spm_sim
        nlohmann_json::nlohmann_json)
    endif()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
    if(suite STREQUAL "pipelines")
      # Stage executables must be built before the pipeline tests run them.
      foreach(stage spm-ident spm-preview spm-lqr spm-rc spm-image spm-report)
        if(TARGET ${stage})
          add_dependencies(${target} ${stage})
        endif()
      endforeach()
    endif()
  endforeach()
endforeach()

# The options contract covers the stages' own config structs too (their headers, spm-report's
# spec.cpp for the Validate() of its specs).
target_sources(test_pipelines_options_contract PRIVATE ${CMAKE_SOURCE_DIR}/pipelines/spm-report/spec.cpp)
target_include_directories(test_pipelines_options_contract PRIVATE ${CMAKE_SOURCE_DIR}/pipelines)

add_subdirectory(bench)
add_subdirectory(fuzz)
