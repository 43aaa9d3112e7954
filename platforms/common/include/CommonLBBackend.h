#ifndef OPENMMLB_COMMONLBBACKEND_H_
#define OPENMMLB_COMMONLBBACKEND_H_

#include "openmm/common/ComputeArray.h"
#include "openmm/common/ComputeContext.h"
#include "openmm/common/ComputeProgram.h"
#include <map>
#include <string>

namespace OpenMMLB {

/**
 * The seam between the device code written once (platforms/common: CommonLBFluid, CommonLBPlatform)
 * and a compute backend (OpenCL, CUDA). Arrays and kernels are OpenMM's ComputeContext's; a backend
 * adds only what ComputeContext does not say: how to compile a kernel source without fast-math, and
 * what the device is called and can hold.
 */
class CommonLBBackend {
public:
    virtual ~CommonLBBackend() {
    }
    virtual OpenMM::ComputeContext& context() const = 0;
    /** "OpenCL" or "CUDA", as in the messages. */
    virtual std::string platformName() const = 0;
    /** The device's name. */
    virtual std::string deviceName() const = 0;
    /** The largest single buffer and the memory the device has, in bytes. */
    virtual long long largestBuffer() const = 0;
    virtual long long totalMemory() const = 0;
    /**
     * A kernel source in the words of platforms/common/kernels/dialect.cc (put in front here), compiled
     * with the defines, with contraction off and no fast-math (OpenMM's compileProgram adds fast-math).
     */
    virtual OpenMM::ComputeProgram compile(const std::string& source, const std::map<std::string, std::string>& defines) const = 0;
};

/** Grow array to hold at least count elements (doubling, from 1024), keeping it where it is big enough. */
void reserveArray(const CommonLBBackend& backend, OpenMM::ComputeArray& array, int count, int elementSize, const char* name);

/** Run kernel (its arguments set) over count items. The kernels loop over their items, so OpenMM's CUDA launch (a
 *  capped number of work items) covers them; the OpenCL backend's kernels launch one work item per item. */
inline void launch(OpenMM::ComputeKernel& kernel, int count) {
    if (count > 0)
        kernel->execute(count, 64);
}

} // namespace OpenMMLB

#endif
