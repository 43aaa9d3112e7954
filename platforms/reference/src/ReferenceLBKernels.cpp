#include "ReferenceLBKernels.h"

using namespace OpenMMLB;

LBFluid* ReferenceCalcLBFluidForceKernel::createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) {
    if (single)
        return new LBFluidT<float>(grid, parameters, NULL);
    return new LBFluidT<double>(grid, parameters, NULL);
}
