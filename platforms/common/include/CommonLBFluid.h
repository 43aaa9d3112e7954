#ifndef OPENMMLB_COMMONLBFLUID_H_
#define OPENMMLB_COMMONLBFLUID_H_

#include "openmmlb/LBFluid.h"
#include "CommonLBBackend.h"
#include "openmm/common/ComputeArray.h"
#include <string>

namespace OpenMMLB {

/**
 * The fluid on a compute device (OpenCL or CUDA, through CommonLBBackend and OpenMM's ComputeContext;
 * written once for both): the populations live on the device, where the sweep (collision
 * and streaming, platforms/common/kernels/lbfluid.cc) and the walls' bounce-back run; LBFluidT's
 * host copy of the populations serves the queries, checkpoints and states set from outside, and is
 * brought up to date only when one of them asks (one download), and sent back before the next sweep
 * after one of them changed it. The arithmetic follows the platform's Precision property
 * (double: the Reference platform's bits; mixed: double; single: float), the storage LBFluidForce's
 * precision. With spheres the sphere links' sums (coupling and bounce-back, eqs. 13-14) run on the
 * device from a copy of the core's links (sent when they change), the rest of each sphere's coupling
 * on the host (LBFluid::finishCoupling, finishBounce); the moves (solid map, eq. 15, relinking) run
 * in the core on the host, on the populations of eq. 15's nodes brought from the device and sent
 * back; the solid map goes to the device for the sweep and the walls (whole after a placement or a
 * checkpoint, else at the nodes a move turned).
 */
template <class Real>
class CommonLBFluid : public LBFluidT<Real> {
public:
    CommonLBFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, const CommonLBBackend& backend, bool doubleArithmetic);
    ~CommonLBFluid();
    void setParameters(const LBFluid::Parameters& parameters);
    std::string describe() const;
    void sweep();
    void couple(std::vector<LBFluid::Coupling>& couplings);
    void bounceBack(const std::vector<LBFluid::Sphere>& movingSpheres);
    void nodeMoments(long long node, double& rho, double u[3]) const;
    void setVelocities(const std::vector<double>& u);
    void totals(double& mass, double momentum[3]) const;
    void wallForces(double forces[3][2][3]) const;
    void sphereLinkMoments(std::vector<double>& forces, std::vector<double>& stresslets) const;
protected:
    void setNodeEquilibrium(long long node, double rho, const double u[3]);
    void writePopulations(std::ostream& stream) const;
    void readPopulations(std::istream& stream);
    void beginNodeAccess(const std::vector<long long>& nodes);
    void endNodeAccess(const std::vector<long long>& nodes);
private:
    /** Bring the device's populations at these places into the host copy, and the host copy's to the device. */
    void gatherToHost(const std::vector<long long>& slots);
    void scatterFromHost(const std::vector<long long>& slots);
    /** The core's sphere links on the device, if they changed since they were sent. */
    void uploadSphereLinks();
    /** The per-sphere sums of the last sphere kernel (12 per sphere), as doubles. */
    void downloadSphereSums(std::vector<double>& sums) const;
    /** The places eq. 15 reads at these nodes and their neighbours (all = true), or writes at these nodes. */
    void nodeSlots(const std::vector<long long>& nodes, bool neighbours, std::vector<long long>& slots) const;
    /** The solid map on the device (for the sweep and the walls), if there are spheres: whole when
     *  stale (placement, checkpoints), else endNodeAccess has sent the nodes a move turned. */
    void uploadOwners();
    /** Bring the host copy up to date (after sweeps or bounce-backs on the device). */
    void toHost() const;
    /** Send the host copy to the device, if it changed there. */
    void toDevice();
    /** The sweep and wall kernels for the parameters' equilibrium and forcing. */
    void compile();
    /** The collision constants and wall links of the current parameters, on the device. */
    void uploadParameters();
    /** The error of an unstable node found by the sweep just run (from its post-collision moments). */
    void reportUnstable(long long node);
    const CommonLBBackend& backend;
    OpenMM::ComputeContext& cc;
    const bool doubleArithmetic;
    mutable bool hostCurrent = true;  // the host copy holds the latest populations
    bool deviceCurrent = false;       // the device holds them
    OpenMM::ComputeArray populations, collision, trouble, owners;
    OpenMM::ComputeArray wallSlots[2], wallShifts, wallBuffer, wallNodes;
    OpenMM::ComputeArray exchangeSlots, exchangeValues; // for gatherToHost and scatterFromHost
    // the sphere links, per sphere in order (start: numSpheres + 1 offsets): direction, places by side, arm, g*
    OpenMM::ComputeArray linkStart, linkDirections, linkSlots[2], linkArms, linkPosts, sphereSums, sphereMotion;
    long long linksOnDevice = -1; // the core's sphereLinksVersion they hold
    OpenMM::ComputeKernel sweepKernel, wallReadKernel, wallWriteKernel, sphereCoupleKernel, sphereBounceKernel, gatherKernel, scatterKernel,
        setOwnersKernel;
    OpenMM::ComputeArray turnedNodes, turnedOwners; // for the map's changes
    bool ownersStale = true; // the whole map goes to the device before the next sweep
    bool nodeAccess = false; // within beginNodeAccess/endNodeAccess: the host copy holds those nodes
    int numWallLinks = 0;
    bool compiledQuadratic = false, compiledForce = false;
};

} // namespace OpenMMLB

#endif
