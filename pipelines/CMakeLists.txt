# pipelines/common: argument parsing, config binding, results writing shared by every stage.
file(GLOB SPM_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/src/*.cpp)
add_library(spm_pipeline STATIC ${SPM_PIPELINE_SOURCES})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/common/src/output.cpp
  PROPERTIES COMPILE_DEFINITIONS "${SPM_VERSION_DEFINITIONS}")
target_include_directories(spm_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common/include)
target_link_libraries(spm_pipeline PUBLIC spm_plants spm_sim tomlplusplus::tomlplusplus
  nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt Threads::Threads PRIVATE OpenSSL::Crypto)

# One executable per folder pipelines/spm-<stage>/ (all its .cpp files).
file(GLOB SPM_STAGE_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/spm-*)
foreach(dir ${SPM_STAGE_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(stage ${dir} NAME)
    file(GLOB stage_sources CONFIGURE_DEPENDS ${dir}/*.cpp)
    add_executable(${stage} ${stage_sources})
    target_link_libraries(${stage} PRIVATE spm_pipeline spm_plants spm_design spm_ident spm_sim)
    if(EXISTS ${dir}/link.cmake)
      include(${dir}/link.cmake)  # extra libraries of that stage (e.g. OpenCV for spm-image)
    endif()
  endif()
endforeach()
