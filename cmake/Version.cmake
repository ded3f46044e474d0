# The git revision is read at configure time and refreshed on every build by a small script,
# so that results.json carries the revision it was computed with.
set(SPM_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/spm_version.h)
add_custom_target(spm_version_header
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${SPM_VERSION_HEADER}
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/WriteVersion.cmake
  BYPRODUCTS ${SPM_VERSION_HEADER})
