# FAISS reads what deepsig writes (issue 11): faiss_roundtrip.cpp loads deepsig's IndexBinaryFlat
# files with faiss::read_index_binary, compares them byte for byte with faiss::write_index_binary,
# and checks that FAISS's k-NN distances equal the database's. Built only where FAISS is found,
# the way bench/CMakeLists.txt finds it: its CMake package (which needs OpenMP), else (Debian's
# libfaiss-dev ships none) its header and library found directly.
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
if(NOT ((TARGET faiss OR TARGET deepsig_faiss) AND TARGET OpenMP::OpenMP_CXX))
  message(STATUS "deepsig: FAISS not found (apt-get install libfaiss-dev), faiss_roundtrip is not built")
  return()
endif()

add_executable(faiss_roundtrip faiss_roundtrip.cpp)
target_link_libraries(faiss_roundtrip PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main)
if(TARGET faiss)
  target_link_libraries(faiss_roundtrip PRIVATE faiss OpenMP::OpenMP_CXX)
else()
  target_link_libraries(faiss_roundtrip PRIVATE deepsig_faiss)
endif()
target_compile_definitions(faiss_roundtrip PRIVATE ${DEEPSIG_TEST_ASSERT_DEFINE}
  DEEPSIG_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/../tmp")
deepsig_target_defaults(faiss_roundtrip)
gtest_discover_tests(faiss_roundtrip DISCOVERY_TIMEOUT 60)
message(STATUS "deepsig: faiss_roundtrip checks the FAISS files against FAISS")
