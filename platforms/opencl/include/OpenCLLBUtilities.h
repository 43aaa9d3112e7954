#ifndef OPENMMLB_OPENCLLBUTILITIES_H_
#define OPENMMLB_OPENCLLBUTILITIES_H_

#include "openmm/opencl/OpenCLArray.h"
#include "openmm/opencl/OpenCLContext.h"

namespace OpenMMLB {

/**
 * Run a kernel on count work items, rounded up to whole groups of 64 (the kernels check their index).
 * One work item per node or link: OpenMM's executeKernel caps the work items at what the device runs
 * at once and expects kernels to loop, which PoCL runs several times slower.
 */
void launchKernel(OpenMM::OpenCLContext& cl, cl::Kernel& kernel, int count);

/** Make an array hold at least count elements of elementSize bytes (at least 1024, growing by doubling). */
void reserveArray(OpenMM::OpenCLContext& cl, OpenMM::OpenCLArray& array, int count, int elementSize, const char* name);

} // namespace OpenMMLB

#endif
