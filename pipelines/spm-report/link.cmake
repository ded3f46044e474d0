# spm-report does no numerics: it links the pipeline common library only (libsim comes with it),
# so that `make reports` does not wait for libident and libdesign to build.
set_property(TARGET ${stage} PROPERTY LINK_LIBRARIES spm_pipeline)
