# libsim: LTI models, discretization, frequency response, simulation (incl. CVODE), actuator nonlinearities,
# the solver-report convention (SolverReport) and the NLopt runner.
file(GLOB_RECURSE SPM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(spm_sim STATIC ${SPM_SIM_SOURCES})
target_include_directories(spm_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OpenCV (core imgproc imgcodecs): STM image formation, atom detection, Delaunay pairs, PNG.
target_include_directories(spm_sim SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(spm_sim PUBLIC ${OpenCV_LIBS})
target_link_libraries(spm_sim PUBLIC Eigen3::Eigen fmt::fmt Threads::Threads  # Threads: sim::ParallelFor
  NLopt::nlopt  # sim::RunNlopt (spm/sim/nlopt_run.h includes nlopt.hpp), the one NLopt runner of libdesign and libplants
  PRIVATE SUNDIALS::cvode SUNDIALS::nvecserial
  LAPACK::LAPACK  # dgebal: the balancing of MakeModalSiso
  # dense direct linear solver of ContinuousSimulator (SUNLinSol_Dense, SUNDenseMatrix)
  SUNDIALS::sunlinsoldense SUNDIALS::sunmatrixdense)
