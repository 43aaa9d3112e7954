#ifndef OPENMMLB_LBFLUIDFORCEIMPL_H_
#define OPENMMLB_LBFLUIDFORCEIMPL_H_

#include "LBFluidForce.h"
#include "openmm/Kernel.h"
#include "openmm/internal/ForceImpl.h"
#include <map>
#include <string>
#include <vector>

namespace OpenMMLB {

class LBFluidForceImpl : public OpenMM::ForceImpl {
public:
    explicit LBFluidForceImpl(const LBFluidForce& owner);
    void initialize(OpenMM::ContextImpl& context);
    const LBFluidForce& getOwner() const {
        return owner;
    }
    void updateContextState(OpenMM::ContextImpl& context) {
    }
    double calcForcesAndEnergy(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy, int groups);
    std::map<std::string, double> getDefaultParameters() {
        return std::map<std::string, double>();
    }
    std::vector<std::string> getKernelNames();
    void updateParametersInContext(OpenMM::ContextImpl& context);
    OpenMM::Kernel& getKernel() {
        return kernel;
    }
    /**
     * The relaxation time tau = 1/2 + 3 nu dt/dx^2 (eq. 12), checked against its stability limit.
     */
    static double computeTau(const LBFluidForce& force, double stepSize);
    /** The smallest tau accepted. */
    static constexpr double minimumTau = 0.51;
    /** The largest wall speed accepted, in lattice units (Mach 0.35). */
    static constexpr double maximumWallSpeed = 0.2;
private:
    static void checkWallSpeeds(const LBFluidForce& force, double stepSize);
    const LBFluidForce& owner;
    OpenMM::Kernel kernel;
    double stepSize = 0; // the LB step the relaxation time was derived from, ps
};

} // namespace OpenMMLB

#endif
