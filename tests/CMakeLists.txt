# C++ tests. Each test body is written once (tests/Test*.h) and built once per platform by a runner
# (platforms/<platform>/tests/Test<Platform>*.cpp) that adds the platform's own tests.
file(GLOB TEST_RUNNERS "${CMAKE_SOURCE_DIR}/platforms/reference/tests/Test*.cpp" "${CMAKE_SOURCE_DIR}/platforms/cpu/tests/Test*.cpp")
if(OPENMMLB_HAS_OPENCL)
  file(GLOB OPENCL_TEST_RUNNERS "${CMAKE_SOURCE_DIR}/platforms/opencl/tests/Test*.cpp")
  list(APPEND TEST_RUNNERS ${OPENCL_TEST_RUNNERS})
endif()
foreach(src ${TEST_RUNNERS})
  get_filename_component(name ${src} NAME_WE)
  if(name MATCHES "^TestReference")
    set(platform Reference)
  elseif(name MATCHES "^TestOpenCL")
    set(platform OpenCL)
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
  if(platform STREQUAL "OpenCL")
    target_compile_definitions(${name} PRIVATE OPENMMLB_TEST_OPENCL)
    add_dependencies(${name} OpenMMLBOpenCL)
  endif()
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# The device kernels compiled as CUDA C++ where nvcc is found (cmake/CompileKernelsForCuda.cmake).
find_program(NVCC_EXECUTABLE nvcc HINTS /usr/local/cuda/bin)
if(NVCC_EXECUTABLE)
  add_test(NAME CudaKernelsCompile
           COMMAND ${CMAKE_COMMAND} -DNVCC=${NVCC_EXECUTABLE} -DKERNELS=${CMAKE_SOURCE_DIR}/platforms/common/kernels
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/cuda_kernels -P ${CMAKE_SOURCE_DIR}/cmake/CompileKernelsForCuda.cmake)
endif()
