# C++ tests. Each test body is written once and run on every platform that has our kernels.
set(OPENMMLB_TEST_PLATFORMS Reference CPU)
file(GLOB TEST_SOURCES "${CMAKE_CURRENT_SOURCE_DIR}/Test*.cpp")
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE OpenMMLB)
  target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_definitions(${name} PRIVATE
    OPENMM_PLUGIN_DIR="${OPENMM_LIBS_DIR}/lib/plugins"
    OPENMMLB_PLUGIN_DIR="${CMAKE_BINARY_DIR}/plugins")
  set_target_properties(${name} PROPERTIES BUILD_RPATH "${CMAKE_BINARY_DIR};${OPENMM_LIBS_DIR}/lib")
  add_dependencies(${name} OpenMMLBReference)
  foreach(platform ${OPENMMLB_TEST_PLATFORMS})
    add_test(NAME ${name}_${platform} COMMAND ${name} ${platform})
  endforeach()
endforeach()
