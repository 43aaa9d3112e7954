#include "CudaLBBackend.h"
#include "LBKernelSources.h"
#include "openmm/cuda/CudaContext.h"
#include "openmm/cuda/CudaProgram.h"
#include <memory>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

ComputeContext& CudaLBBackend::context() const {
    return cu;
}

string CudaLBBackend::deviceName() const {
    char name[256];
    if (cuDeviceGetName(name, sizeof(name), cu.getDevice()) != CUDA_SUCCESS)
        return "(unnamed CUDA device)";
    return name;
}

long long CudaLBBackend::largestBuffer() const {
    return totalMemory(); // CUDA has no limit on one allocation below the device's memory
}

long long CudaLBBackend::totalMemory() const {
    size_t bytes = 0;
    cuDeviceTotalMem(&bytes, cu.getDevice());
    return (long long) bytes;
}

ComputeProgram CudaLBBackend::compile(const string& source, const map<string, string>& defines) const {
    // --fmad=false, not OpenMM's default --use_fast_math: no contraction, no flushed NaNs
    CUmodule module = cu.createModule(lbKernelSources::dialect + source, defines, "--fmad=false");
    return make_shared<CudaProgram>(cu, module);
}
