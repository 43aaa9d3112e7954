cmake_minimum_required(VERSION 3.18)
project(OpenMMLB VERSION 0.1.0 LANGUAGES CXX)

# openmm-lb: lattice-Boltzmann fluid and fibres for OpenMM.
# Built against the PyPI openmm wheel found through the Python interpreter.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
option(OPENMMLB_BUILD_TESTS "Build the C++ tests (run with ctest)" OFF)
set(OPENMMLB_OPENMM_VERSION "8.6.1" CACHE STRING "The exact openmm wheel version this plugin is built for")

find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)

# Locate the openmm wheel: headers and libraries live in site-packages/OpenMM.libs.
execute_process(
  COMMAND "${Python3_EXECUTABLE}" -c "import os, openmm.version as v; print(v.short_version); print(os.path.dirname(v.openmm_library_path))"
  OUTPUT_VARIABLE _omm_out RESULT_VARIABLE _omm_rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT _omm_rc EQUAL 0)
  message(FATAL_ERROR "Could not import openmm with ${Python3_EXECUTABLE}; install openmm==${OPENMMLB_OPENMM_VERSION} first")
endif()
string(REPLACE "\n" ";" _omm_out "${_omm_out}")
list(GET _omm_out 0 OPENMM_FOUND_VERSION)
list(GET _omm_out 1 OPENMM_LIBS_DIR)
if(NOT OPENMM_FOUND_VERSION VERSION_EQUAL OPENMMLB_OPENMM_VERSION)
  message(FATAL_ERROR "openmm ${OPENMM_FOUND_VERSION} found, but this plugin is pinned to ${OPENMMLB_OPENMM_VERSION}")
endif()
set(OPENMM_INCLUDE_DIR "${OPENMM_LIBS_DIR}/include")
find_library(OPENMM_LIBRARY OpenMM PATHS "${OPENMM_LIBS_DIR}/lib" NO_DEFAULT_PATH REQUIRED)
message(STATUS "openmm ${OPENMM_FOUND_VERSION}: ${OPENMM_LIBS_DIR}")

set(API_INCLUDE_DIRS "${CMAKE_CURRENT_SOURCE_DIR}/openmmapi/include"
                     "${CMAKE_CURRENT_SOURCE_DIR}/serialization/include"
                     "${CMAKE_CURRENT_SOURCE_DIR}/core/include")

# The core: every formula and the kernels' logic, no platform type (core/include/openmmlb/PlatformSeam.h
# declares what a platform provides). Built into the API library, which the platforms' plugins share.
file(GLOB CORE_SOURCES core/src/*.cpp)
add_library(OpenMMLBCore OBJECT ${CORE_SOURCES})
target_include_directories(OpenMMLBCore PUBLIC ${API_INCLUDE_DIRS} "${OPENMM_INCLUDE_DIR}")
set_target_properties(OpenMMLBCore PROPERTIES POSITION_INDEPENDENT_CODE ON)
# No fused multiply-adds anywhere: the CPU sweep repeats the Reference sweep's operations in the same
# order, and the two platforms agree to the last bit in double precision.
target_compile_options(OpenMMLBCore PRIVATE -ffp-contract=off)

# The API library: forces, integrator, kernel interfaces, serialization proxies, and the core.
file(GLOB API_SOURCES openmmapi/src/*.cpp serialization/src/*.cpp)
add_library(OpenMMLB SHARED ${API_SOURCES} $<TARGET_OBJECTS:OpenMMLBCore>)
target_include_directories(OpenMMLB PUBLIC ${API_INCLUDE_DIRS} "${OPENMM_INCLUDE_DIR}")
target_link_libraries(OpenMMLB PUBLIC "${OPENMM_LIBRARY}")
find_package(Threads REQUIRED)
target_link_libraries(OpenMMLB PUBLIC Threads::Threads)
target_compile_options(OpenMMLB PRIVATE -ffp-contract=off)
set_target_properties(OpenMMLB PROPERTIES INSTALL_RPATH "$ORIGIN;$ORIGIN/../OpenMM.libs/lib")

# The Reference kernels: the readable specification of every formula.
file(GLOB REFERENCE_SOURCES platforms/reference/src/*.cpp)
add_library(OpenMMLBReference SHARED ${REFERENCE_SOURCES})
target_include_directories(OpenMMLBReference PRIVATE platforms/reference/include
                           "${OPENMM_INCLUDE_DIR}/openmm/reference")
target_link_libraries(OpenMMLBReference PRIVATE OpenMMLB)
set_target_properties(OpenMMLBReference PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugins"
  INSTALL_RPATH "$ORIGIN/..;$ORIGIN/../../OpenMM.libs/lib;$ORIGIN/../../OpenMM.libs/lib/plugins")

# The CPU kernels: the Reference platform's seam with its hot parts replaced (vectorised, threaded
# sweeps on the CPU platform's thread pool, fibres in parallel).
find_library(OPENMM_CPU_LIBRARY OpenMMCPU PATHS "${OPENMM_LIBS_DIR}/lib/plugins" NO_DEFAULT_PATH REQUIRED)
file(GLOB CPU_SOURCES platforms/cpu/src/*.cpp)
# The row sweep, built once per instruction set and chosen at run time (platforms/cpu/include/CpuSweep.h):
# the library runs on any x86-64 host, at that host's best.
set(CPU_SWEEP_BUILDS "AVX512|-march=x86-64-v4,-mprefer-vector-width=512|64"
                     "AVX2|-march=x86-64-v3|32"
                     "Baseline|-march=x86-64|16")
set(CPU_SWEEP_OBJECTS "")
foreach(build ${CPU_SWEEP_BUILDS})
  string(REPLACE "|" ";" parts "${build}")
  list(GET parts 0 isa)
  list(GET parts 1 flags)
  list(GET parts 2 bytes)
  string(REPLACE "," ";" flags "${flags}")
  add_library(OpenMMLBCPUSweep${isa} OBJECT platforms/cpu/sweep/CpuSweep.cpp)
  target_include_directories(OpenMMLBCPUSweep${isa} PRIVATE platforms/cpu/include ${API_INCLUDE_DIRS} "${OPENMM_INCLUDE_DIR}")
  target_compile_definitions(OpenMMLBCPUSweep${isa} PRIVATE OPENMMLB_VECTOR_BYTES=${bytes} OPENMMLB_SWEEP_TABLE=sweepKernels${isa})
  target_compile_options(OpenMMLBCPUSweep${isa} PRIVATE -O3 -fopenmp-simd -ffp-contract=off ${flags})
  set_target_properties(OpenMMLBCPUSweep${isa} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  list(APPEND CPU_SWEEP_OBJECTS $<TARGET_OBJECTS:OpenMMLBCPUSweep${isa}>)
endforeach()
add_library(OpenMMLBCPU SHARED ${CPU_SOURCES} platforms/reference/src/ReferenceLBPlatform.cpp ${CPU_SWEEP_OBJECTS})
target_include_directories(OpenMMLBCPU PRIVATE platforms/cpu/include platforms/reference/include
                           "${OPENMM_INCLUDE_DIR}/openmm/cpu" "${OPENMM_INCLUDE_DIR}/openmm/reference")
target_link_libraries(OpenMMLBCPU PRIVATE OpenMMLB "${OPENMM_CPU_LIBRARY}")
target_compile_options(OpenMMLBCPU PRIVATE -O3 -ffp-contract=off)
set_target_properties(OpenMMLBCPU PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugins"
  INSTALL_RPATH "$ORIGIN/..;$ORIGIN/../../OpenMM.libs/lib;$ORIGIN/../../OpenMM.libs/lib/plugins")

# The device platforms (OpenCL, CUDA): the fluid on a compute device. The kernels are written once in
# platforms/common/kernels (embedded as strings, compiled by OpenMM's device context at run time) and so
# is the host side (platforms/common/src, over OpenMM's ComputeContext); each backend adds a few lines
# (platforms/opencl, platforms/cuda). OpenCL is built when the OpenCL headers and loader are found
# (Debian: opencl-c-headers, opencl-clhpp-headers, ocl-icd-opencl-dev); CUDA when the CUDA toolkit's
# headers and driver library (or its stub) are found, and libOpenMMCUDA (pip install openmm-cuda-12).
file(GLOB DEVICE_KERNELS platforms/common/kernels/*.cc)
file(GLOB COMMON_DEVICE_SOURCES platforms/common/src/*.cpp)
set(KERNEL_STRINGS "${CMAKE_BINARY_DIR}/generated/LBKernelSources.cpp")
string(REPLACE ";" "," _kernel_list "${DEVICE_KERNELS}")
add_custom_command(
  OUTPUT "${KERNEL_STRINGS}" "${CMAKE_BINARY_DIR}/generated/LBKernelSources.h"
  COMMAND ${CMAKE_COMMAND} -DKERNELS=${_kernel_list} -DOUT=${KERNEL_STRINGS}
          -DOUT_HEADER=${CMAKE_BINARY_DIR}/generated/LBKernelSources.h -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedKernels.cmake"
  DEPENDS ${DEVICE_KERNELS} "${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedKernels.cmake"
  COMMENT "Device kernels as C++ strings")
# One device plugin: its backend's sources with the common ones, linked to OpenMM's platform library.
function(add_device_plugin target backend_dir)
  file(GLOB sources ${backend_dir}/src/*.cpp)
  add_library(${target} SHARED ${sources} ${COMMON_DEVICE_SOURCES} "${KERNEL_STRINGS}")
  target_include_directories(${target} PRIVATE ${backend_dir}/include platforms/common/include "${CMAKE_BINARY_DIR}/generated")
  target_link_libraries(${target} PRIVATE OpenMMLB)
  target_compile_options(${target} PRIVATE -O2 -ffp-contract=off)
  # every symbol resolved at link time (the CUDA plugin is only linked where there is no GPU to load it)
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  set_target_properties(${target} PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/plugins"
    INSTALL_RPATH "$ORIGIN/..;$ORIGIN/../../OpenMM.libs/lib;$ORIGIN/../../OpenMM.libs/lib/plugins")
  install(TARGETS ${target} LIBRARY DESTINATION openmmlb/plugins)
endfunction()

option(OPENMMLB_BUILD_OPENCL "Build the OpenCL platform's kernels when OpenCL is found" ON)
find_path(OPENCL_HEADERS_DIR CL/opencl.h)
find_library(OPENCL_LOADER OpenCL)
find_library(OPENMM_OPENCL_LIBRARY OpenMMOpenCL PATHS "${OPENMM_LIBS_DIR}/lib/plugins" NO_DEFAULT_PATH)
set(OPENMMLB_HAS_OPENCL OFF)
if(OPENMMLB_BUILD_OPENCL AND OPENCL_HEADERS_DIR AND OPENCL_LOADER AND OPENMM_OPENCL_LIBRARY)
  set(OPENMMLB_HAS_OPENCL ON)
  add_device_plugin(OpenMMLBOpenCL platforms/opencl)
  target_include_directories(OpenMMLBOpenCL PRIVATE "${OPENMM_INCLUDE_DIR}/openmm/opencl" "${OPENCL_HEADERS_DIR}")
  target_compile_definitions(OpenMMLBOpenCL PRIVATE CL_TARGET_OPENCL_VERSION=300)
  target_link_libraries(OpenMMLBOpenCL PRIVATE "${OPENMM_OPENCL_LIBRARY}" "${OPENCL_LOADER}")
  message(STATUS "openmm-lb: building the OpenCL platform's kernels (${OPENCL_LOADER})")
else()
  message(STATUS "openmm-lb: no OpenCL headers and loader found; the OpenCL platform's kernels are not built")
endif()

option(OPENMMLB_BUILD_CUDA "Build the CUDA platform's kernels when CUDA and libOpenMMCUDA are found" ON)
find_package(CUDAToolkit QUIET)
find_library(OPENMM_CUDA_LIBRARY OpenMMCUDA PATHS "${OPENMM_LIBS_DIR}/lib/plugins" NO_DEFAULT_PATH)
set(OPENMMLB_HAS_CUDA OFF)
if(OPENMMLB_BUILD_CUDA AND CUDAToolkit_FOUND AND TARGET CUDA::cuda_driver AND OPENMM_CUDA_LIBRARY)
  set(OPENMMLB_HAS_CUDA ON)
  add_device_plugin(OpenMMLBCUDA platforms/cuda)
  target_include_directories(OpenMMLBCUDA PRIVATE "${OPENMM_INCLUDE_DIR}/openmm/cuda")
  target_link_libraries(OpenMMLBCUDA PRIVATE "${OPENMM_CUDA_LIBRARY}" CUDA::cuda_driver)
  message(STATUS "openmm-lb: building the CUDA platform's kernels (CUDA ${CUDAToolkit_VERSION}, ${OPENMM_CUDA_LIBRARY})")
else()
  message(STATUS "openmm-lb: no CUDA toolkit or no libOpenMMCUDA (pip install openmm-cuda-12) found; the CUDA platform's kernels are not built")
endif()

# The Python module (SWIG >= 4.4 from PyPI: its runtime must match openmm's).
get_filename_component(_py_bin_dir "${Python3_EXECUTABLE}" DIRECTORY)
find_program(SWIG_EXECUTABLE swig HINTS "${_py_bin_dir}" REQUIRED)
execute_process(COMMAND "${SWIG_EXECUTABLE}" -version OUTPUT_VARIABLE _swig_ver)
string(REGEX MATCH "SWIG Version ([0-9.]+)" _m "${_swig_ver}")
if(CMAKE_MATCH_1 VERSION_LESS 4.4)
  message(FATAL_ERROR "SWIG ${CMAKE_MATCH_1} at ${SWIG_EXECUTABLE} is too old: need >= 4.4 (pip install swig==4.5.1)")
endif()
set(SWIG_INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}/python/openmmlb.i")
set(SWIG_WRAPPER "${CMAKE_BINARY_DIR}/python/OpenMMLBWrapper.cpp")
file(GLOB API_HEADERS openmmapi/include/*.h)
# The Python docstrings come from the C++ doc comments.
set(DOCSTRINGS "${CMAKE_BINARY_DIR}/python/docstrings.i")
add_custom_command(
  OUTPUT "${DOCSTRINGS}"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${CMAKE_BINARY_DIR}/python"
  COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/python/make_docstrings.py" "${DOCSTRINGS}" ${API_HEADERS}
  DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/python/make_docstrings.py" ${API_HEADERS}
  COMMENT "Python docstrings from the C++ doc comments")
add_custom_command(
  OUTPUT "${SWIG_WRAPPER}" "${CMAKE_BINARY_DIR}/python/core.py"
  COMMAND ${CMAKE_COMMAND} -E make_directory "${CMAKE_BINARY_DIR}/python"
  COMMAND "${SWIG_EXECUTABLE}" -python -c++ -w325,314,453,401,503
          -I${OPENMM_INCLUDE_DIR} -I${CMAKE_CURRENT_SOURCE_DIR}/openmmapi/include -I${CMAKE_BINARY_DIR}/python
          -outdir "${CMAKE_BINARY_DIR}/python" -o "${SWIG_WRAPPER}" "${SWIG_INTERFACE}"
  DEPENDS "${SWIG_INTERFACE}" ${API_HEADERS} "${DOCSTRINGS}"
  COMMENT "SWIG: python/openmmlb.i")
execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
                OUTPUT_VARIABLE NUMPY_INCLUDE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
python3_add_library(_core MODULE WITH_SOABI "${SWIG_WRAPPER}")
target_include_directories(_core PRIVATE "${NUMPY_INCLUDE_DIR}")
target_link_libraries(_core PRIVATE OpenMMLB)
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN;$ORIGIN/../OpenMM.libs/lib")

install(TARGETS OpenMMLB _core LIBRARY DESTINATION openmmlb)
install(TARGETS OpenMMLBReference OpenMMLBCPU LIBRARY DESTINATION openmmlb/plugins)
install(FILES "${CMAKE_BINARY_DIR}/python/core.py" DESTINATION openmmlb)
if(NOT SKBUILD)
  install(DIRECTORY python/openmmlb/ DESTINATION openmmlb)
endif()

if(OPENMMLB_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
