# libident: FRF estimation and import, ERA, refinement, validation. Depends on libsim only.
file(GLOB_RECURSE SPM_IDENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT SPM_IDENT_SOURCES)
  # Until the library has sources it is a header-only interface target.
  add_library(spm_ident INTERFACE)
  target_include_directories(spm_ident INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(spm_ident INTERFACE spm_sim)
  return()
endif()
add_library(spm_ident STATIC ${SPM_IDENT_SOURCES})
target_include_directories(spm_ident PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spm_ident PUBLIC spm_sim PRIVATE PkgConfig::FFTW3 PkgConfig::MATIO ZLIB::ZLIB NLopt::nlopt)
