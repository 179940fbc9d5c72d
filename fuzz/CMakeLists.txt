# libFuzzer targets for every parser of untrusted input (clang only). Each links with
# -fsanitize=fuzzer plus ASan and UBSan. fuzz/run.sh runs them over a seed corpus built from
# the sample data plus the kept corpus in fuzz/corpus/<target>/ (minimized crashers found so far).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DEEPSIG_BUILD_FUZZERS needs clang (CXX=clang++)")
endif()
file(GLOB DEEPSIG_FUZZ_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp")
foreach(src IN LISTS DEEPSIG_FUZZ_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE deepsig::deepsig)
  target_compile_definitions(${name} PRIVATE DEEPSIG_ENABLE_ASSERTS=1)
  target_compile_options(${name} PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
