# libplants: the calibrated stand-ins for the unpublished hardware of the studies (the NPXY100A
# stage of Braker & Pao, the PicoPlus tube of Aridogan, Shan & Leang) and their truth loops.
# They are calibrated by running libdesign's controllers (NLopt), so they sit above libdesign.
file(GLOB_RECURSE SPM_PLANTS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(spm_plants STATIC ${SPM_PLANTS_SOURCES})
target_include_directories(spm_plants PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spm_plants PUBLIC spm_design spm_sim PRIVATE NLopt::nlopt)
