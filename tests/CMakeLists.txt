# C++ tests. Each test body is written once (tests/Test*.h) and built once per platform by a runner
# (platforms/<platform>/tests/Test<Platform>*.cpp) that adds the platform's own tests.
file(GLOB TEST_RUNNERS "${CMAKE_SOURCE_DIR}/platforms/reference/tests/Test*.cpp" "${CMAKE_SOURCE_DIR}/platforms/cpu/tests/Test*.cpp")
foreach(src ${TEST_RUNNERS})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^TestReference")
    set(platform Reference)
  else()
    set(platform CPU)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE OpenMMLB)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_SOURCE_DIR}/openmmapi/include")
  target_compile_definitions(${name} PRIVATE
    OPENMMLB_TEST_PLATFORM="${platform}"
    OPENMM_PLUGIN_DIR="${OPENMM_LIBS_DIR}/lib/plugins"
    OPENMMLB_PLUGIN_DIR="${CMAKE_BINARY_DIR}/plugins")
  set_target_properties(${name} PROPERTIES BUILD_RPATH "${CMAKE_BINARY_DIR};${OPENMM_LIBS_DIR}/lib")
  add_dependencies(${name} OpenMMLBReference OpenMMLBCPU)
  add_test(NAME ${name} COMMAND ${name})
endforeach()
