# FAISS reads what deepsig writes (issue 11): faiss_roundtrip.cpp loads deepsig's IndexBinaryFlat
# files with faiss::read_index_binary, compares them byte for byte with faiss::write_index_binary,
# and checks that FAISS's k-NN distances equal the database's. Built only where FAISS is found
# (cmake/deepsig_faiss.cmake).
include(${PROJECT_SOURCE_DIR}/cmake/deepsig_faiss.cmake)
if(NOT DEEPSIG_FAISS_TARGET)
  message(STATUS "deepsig: FAISS not found (apt-get install libfaiss-dev), faiss_roundtrip is not built")
  return()
endif()

add_executable(faiss_roundtrip faiss_roundtrip.cpp)
target_link_libraries(faiss_roundtrip PRIVATE deepsig::deepsig GTest::gtest GTest::gtest_main ${DEEPSIG_FAISS_TARGET})
target_compile_definitions(faiss_roundtrip PRIVATE ${DEEPSIG_TEST_ASSERT_DEFINE}
  DEEPSIG_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/../tmp")
deepsig_target_defaults(faiss_roundtrip)
gtest_discover_tests(faiss_roundtrip DISCOVERY_TIMEOUT 60)
message(STATUS "deepsig: faiss_roundtrip checks the FAISS files against FAISS")
