# libdesign: optimal inverse and preview, pole placement, Riccati, observers, inverse and
# constrained LQR, repetitive control. Uses libsim only (not libident).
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
target_link_libraries(spm_design PUBLIC spm_sim PRIVATE PkgConfig::IPOPT NLopt::nlopt)
