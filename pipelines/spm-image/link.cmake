# spm-image: OpenCV (image formation, atom detection, Delaunay, PNG encoding through libsim).
target_include_directories(spm-image SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(spm-image PRIVATE ${OpenCV_LIBS})
