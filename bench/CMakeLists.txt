# Google Benchmark programs, one per hot path (bench/bench_*.cpp), each measuring its
# baseline in the same binary so ratios come from one run. DEEPSIG_BENCH_NATIVE=ON adds
# -march=native to these programs only (never to the library target); docs/benchmarks.md
# says which numbers used it.
find_package(benchmark REQUIRED)
find_package(Eigen3 3.3 QUIET NO_MODULE)
# FAISS (optional) for bench_knn's comparison with faiss::IndexBinaryFlat.
include(${PROJECT_SOURCE_DIR}/cmake/deepsig_faiss.cmake)

file(GLOB DEEPSIG_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp")
foreach(src IN LISTS DEEPSIG_BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE deepsig::deepsig benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE DEEPSIG_SAMPLE_DIR="${PROJECT_SOURCE_DIR}/data")
  if(TARGET Eigen3::Eigen)
    target_link_libraries(${name} PRIVATE Eigen3::Eigen)
    target_compile_definitions(${name} PRIVATE DEEPSIG_HAVE_EIGEN=1)
  endif()
  if(name STREQUAL "bench_knn" AND DEEPSIG_FAISS_TARGET)
    target_link_libraries(${name} PRIVATE ${DEEPSIG_FAISS_TARGET})
    target_compile_definitions(${name} PRIVATE DEEPSIG_HAVE_FAISS=1)
    message(STATUS "deepsig: bench_knn compares with FAISS")
  endif()
  if(DEEPSIG_BENCH_NATIVE)
    target_compile_options(${name} PRIVATE -march=native)
  endif()
  deepsig_target_defaults(${name})
endforeach()
