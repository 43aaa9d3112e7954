#include "CpuLBKernelFactory.h"
#include "CpuLBPlatform.h"
#include "openmmlb/CoreKernels.h"
#include "openmmlb/PluginSupport.h"
#include "CpuPlatform.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmmlb/WorkerPool.h"
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <algorithm>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

// Our own (empty) registerPlatforms: without it the loader would find libOpenMMCPU's through our
// dependency on it and register the CPU platform a second time.
extern "C" OPENMM_EXPORT void registerPlatforms() {
}

/* The CPU platform's kernels, registered on the CPU platform only (found by name). */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    registerKernelFactoryOn("CPU", new CpuLBKernelFactory());
}

KernelImpl* CpuLBKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    // One WorkerPool per Context, sized by the platform's "Threads" property, for its fluid and its
    // integrator (their workers would otherwise compete for the cores).
    const int numThreads = CpuPlatform::getPlatformData(context).threads.getNumThreads();
    // The Python package refuses bad values before OpenMM makes its pool; this is the bound for C++ users.
    const int hardware = max(1, (int) thread::hardware_concurrency()), bound = max(64, 8*hardware);
    if (numThreads < 1 || numThreads > bound) {
        stringstream msg;
        msg << (name == IntegrateFibreStepKernel::Name() ? "FibreIntegrator" : "LBFluidForce") << ": the CPU platform's Threads property is "
            << numThreads << "; it must be an integer from 1 to " << bound << " (8 times this machine's " << hardware
            << " hardware threads, at least 64)";
        throw OpenMMException(msg.str());
    }
    const shared_ptr<WorkerPool> threads = sharedPerContext<WorkerPool>(context, [&]() { return make_shared<WorkerPool>(numThreads); });
    const shared_ptr<const LBPlatform> seam = make_shared<CpuLBPlatform>(threads);
    if (name == CalcLBFluidForceKernel::Name())
        return new CoreCalcLBFluidForceKernel(name, platform, seam);
    if (name == IntegrateFibreStepKernel::Name())
        return new CoreIntegrateFibreStepKernel(name, platform, seam);
    throw OpenMMException((std::string("openmm-lb: tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
