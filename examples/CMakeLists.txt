# The example programs. `deepsig` is the command the README runs.
file(GLOB DEEPSIG_EXAMPLE_DIRS LIST_DIRECTORIES true CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(dir IN LISTS DEEPSIG_EXAMPLE_DIRS)
  if(IS_DIRECTORY ${dir})
    get_filename_component(name ${dir} NAME)
    file(GLOB srcs CONFIGURE_DEPENDS "${dir}/*.cpp")
    if(srcs)
      # Target names get a prefix (the library target is already called `deepsig`); the
      # program keeps the folder's name.
      add_executable(example_${name} ${srcs})
      set_target_properties(example_${name} PROPERTIES OUTPUT_NAME ${name}
        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
      target_link_libraries(example_${name} PRIVATE deepsig::deepsig)
      deepsig_target_defaults(example_${name})
    endif()
  endif()
endforeach()
