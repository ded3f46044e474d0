# The project version is a compile definition; the git revision is read when a stage runs
# (pipelines/common/src/output.cpp, GitRevision), so that a commit relinks nothing and a second
# `make reproduce` does no work. Only output.cpp sees these definitions (one object per clone
# misses the ccache, not every file).
set(SPM_VERSION_DEFINITIONS SPM_VERSION="${PROJECT_VERSION}" SPM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
