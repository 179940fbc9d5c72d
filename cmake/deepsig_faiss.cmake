# FAISS (optional), for bench_knn's comparison and tests/faiss/: its CMake package (which needs
# OpenMP), else (Debian's libfaiss-dev ships none) its header and library found directly, as
# the INTERFACE target deepsig_faiss. Sets DEEPSIG_FAISS_TARGET to the target to link (empty
# when FAISS or OpenMP is missing). Included from bench/ and tests/faiss/: the packages are
# looked up again in each (their imported targets are visible only where they are found), the
# INTERFACE target is created once.
find_package(OpenMP QUIET)
find_package(faiss CONFIG QUIET)
if(NOT TARGET faiss AND NOT TARGET deepsig_faiss)
  find_path(DEEPSIG_FAISS_INCLUDE faiss/IndexBinaryFlat.h)
  find_library(DEEPSIG_FAISS_LIBRARY faiss)
  find_package(BLAS QUIET)
  find_package(LAPACK QUIET)
  if(DEEPSIG_FAISS_INCLUDE AND DEEPSIG_FAISS_LIBRARY AND TARGET OpenMP::OpenMP_CXX)
    add_library(deepsig_faiss INTERFACE)
    target_include_directories(deepsig_faiss INTERFACE ${DEEPSIG_FAISS_INCLUDE})
    target_link_libraries(deepsig_faiss INTERFACE ${DEEPSIG_FAISS_LIBRARY} OpenMP::OpenMP_CXX ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES})
  endif()
endif()
set(DEEPSIG_FAISS_TARGET "")
if(TARGET OpenMP::OpenMP_CXX)
  if(TARGET faiss)
    set(DEEPSIG_FAISS_TARGET faiss OpenMP::OpenMP_CXX)
  elseif(TARGET deepsig_faiss)
    set(DEEPSIG_FAISS_TARGET deepsig_faiss)
  endif()
endif()
