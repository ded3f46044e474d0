# libdesign, one folder per method (headers in include/spm/design/<method>, sources in src/<method>):
#   lq/          LQ design and constrained LQR (Braker & Pao): Riccati, placement, observer,
#                integral augmentation, inverse LQR, CLQR and its Riccati interior point,
#                setpoint tracking, the pole recipes;
#   inversion/   optimal inversion and preview (Zou & Devasia): optimal inverse, stable/unstable
#                split, root locus, preview, raster references;
#   repetitive/  repetitive control (Aridogan, Shan & Leang): PID, RC loop, RC analysis and sweep,
#                scan references, tracking errors.
# Uses libsim only (not libident). The calibrated stand-in plants are in libplants, above it.
file(GLOB_RECURSE SPM_DESIGN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT SPM_DESIGN_SOURCES)
  # Until the library has sources it is a header-only interface target.
  add_library(spm_design INTERFACE)
  target_include_directories(spm_design INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(spm_design INTERFACE spm_sim)
  return()
endif()
add_library(spm_design STATIC ${SPM_DESIGN_SOURCES})
target_include_directories(spm_design PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spm_design PUBLIC spm_sim PRIVATE PkgConfig::IPOPT NLopt::nlopt LAPACK::LAPACK)
