#include "ReferenceLBPlatform.h"
#include "openmm/internal/ContextImpl.h"
#include "ReferencePlatform.h"

using namespace OpenMMLB;
using namespace OpenMM;

ParticleArrays ReferenceLBPlatform::particles(ContextImpl& context) const {
    ReferencePlatform::PlatformData& data = *reinterpret_cast<ReferencePlatform::PlatformData*>(context.getPlatformData());
    return ParticleArrays{data.positions, data.velocities, data.forces, &data.time, &data.stepCount};
}

LBFluid* ReferenceLBPlatform::createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const {
    if (single)
        return new LBFluidT<float>(grid, parameters, NULL);
    return new LBFluidT<double>(grid, parameters, NULL);
}
