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
 * precision. With spheres the sphere links are built on the device from its solid map at every move
 * (sphereLinks, with each sphere's exact drag sums, which the host reads back), and their sums
 * (coupling and bounce-back, eqs. 13-14) run there, the rest of each sphere's coupling on the host
 * (LBFluid::finishCoupling, finishBounce); eq. 15 at the nodes a move turns runs on the device
 * (coverUncover), the solid map's proposal and commit in the core on the host; the map goes to the
 * device whole after a placement or a checkpoint, else at the nodes whose owner a move changed.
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
    void coverAndUncover(const std::vector<long long>& nodes, const std::vector<LBFluid::Sphere>& newSpheres, bool impulses,
                         std::vector<LBFluid::Wrench>& impulse);
    void linkSpheres(bool all, const std::vector<long long>& changed);
    bool relinksOnHost() const {
        return false;
    }
private:
    /** The core's sphere links (links.sphere) from the map, for the host's queries, if the device rebuilt them since. */
    void hostLinks() const;
    /** The solid map on the device (for the sweep and the walls), if there are spheres: whole when
     *  stale (placement, checkpoints), else coverAndUncover has set the nodes a move turned. */
    void uploadOwners();
    /** The map at count nodes from records of stride ints on the device: the node first, its owner at field. */
    void setOwners(OpenMM::ComputeArray& records, int stride, int field, int count);
    /** Bit d set for walls on axis d (the kernels' walls argument). */
    int wallBits() const;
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
    OpenMM::ComputeArray pairSlots[2], pairShifts[2], pairNodes[2]; // the wall links in pairs (a's places; a's and b's shifts, nodes)
    // the sphere links, built on the device (sphereLinks), per sphere in order from linkStart to linkEnd:
    // direction, places by side, arm, g*; the spheres' boxes and the builds' counts and exact sums
    OpenMM::ComputeArray linkStart, linkEnd, linkDirections, linkSlots[2], linkArms, linkPosts, sphereSums, sphereMotion;
    OpenMM::ComputeArray linkBoxes, linkResults, changedNodes; // boxes and builds; the builds' counts and sums; (node, owner) of a move's changes
    std::vector<int> linkCapacity;      // per sphere, the room its links have on the device
    std::vector<long long> linkCount;   // and how many it has
    mutable bool hostLinksStale = false; // links.sphere is not the map's (the device built the links since)
    OpenMM::ComputeKernel sweepKernel, wallPairKernel, sphereCoupleKernel, sphereBounceKernel, coverKernel, setOwnersKernel, sphereLinksKernel;
    // eq. 15's nodes (index, owner before, mark: 3 each), their impulses (6 each); the spheres after the move (9 each)
    OpenMM::ComputeArray turnedNodes, turnedImpulses, movedSpheres;
    bool ownersStale = true; // the whole map goes to the device before the next sweep
    int numWallPairs = 0;
    bool compiledQuadratic = false, compiledForce = false;
};

} // namespace OpenMMLB

#endif
