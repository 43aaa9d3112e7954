#include "OpenCLLBUtilities.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

void OpenMMLB::launchKernel(OpenCLContext& cl, cl::Kernel& kernel, int count) {
    const int group = 64;
    if (count == 0)
        return;
    try {
        cl.getQueue().enqueueNDRangeKernel(kernel, cl::NullRange, cl::NDRange((count + group - 1)/group*group), cl::NDRange(group));
    }
    catch (const cl::Error& error) {
        stringstream msg;
        msg << "LBFluidForce: the OpenCL kernel " << kernel.getInfo<CL_KERNEL_FUNCTION_NAME>() << " could not be launched on "
            << count << " work items (OpenCL error " << error.err() << ")";
        throw OpenMMException(msg.str());
    }
}

void OpenMMLB::reserveArray(OpenCLContext& cl, OpenCLArray& array, int count, int elementSize, const char* name) {
    if (array.isInitialized() && (int) array.getSize() >= count)
        return;
    const int size = max(max(count, 1024), array.isInitialized() ? 2*(int) array.getSize() : 0);
    if (array.isInitialized())
        array.resize(size);
    else
        array.initialize(cl, size, elementSize, name);
}
