#ifndef OPENMMLB_REFERENCELBPLATFORM_H_
#define OPENMMLB_REFERENCELBPLATFORM_H_

/*
 * The Reference platform's side of the seam (PlatformSeam.h): the particles in the Reference
 * platform's arrays, the readable fluid (LBFluidT, node by node), the fibres one after another.
 * The CPU platform, whose Contexts keep their particles in the same arrays, derives from it.
 */

#include "openmmlb/PlatformSeam.h"

namespace OpenMMLB {

class ReferenceLBPlatform : public LBPlatform {
public:
    ParticleArrays particles(OpenMM::ContextImpl& context) const;
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const;
    /** The System's custom bond, compound bond, external and harmonic bond forces add into the force array. */
    bool directForces() const {
        return true;
    }
};

} // namespace OpenMMLB

#endif
