#ifndef OPENMMLB_REFERENCELBKERNELS_H_
#define OPENMMLB_REFERENCELBKERNELS_H_

#include "internal/CommonLBKernels.h"

namespace OpenMMLB {

/** The fluid on the Reference platform: the plain sweep of LBFluidT, double-precision arithmetic. */
class ReferenceCalcLBFluidForceKernel : public CommonCalcLBFluidForceKernel {
public:
    ReferenceCalcLBFluidForceKernel(std::string name, const OpenMM::Platform& platform) : CommonCalcLBFluidForceKernel(name, platform) {
    }
protected:
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single);
};

/** The integrator on the Reference platform: one fibre after the other. */
class ReferenceIntegrateFibreStepKernel : public CommonIntegrateFibreStepKernel {
public:
    ReferenceIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform) : CommonIntegrateFibreStepKernel(name, platform) {
    }
};

} // namespace OpenMMLB

#endif
