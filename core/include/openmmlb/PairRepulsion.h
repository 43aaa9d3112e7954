#ifndef OPENMMLB_PAIRREPULSION_H_
#define OPENMMLB_PAIRREPULSION_H_

#include "openmm/Vec3.h"
#include <string>
#include <vector>

namespace OpenMM {
class CustomNonbondedForce;
}

namespace OpenMMLB {

/**
 * The short-range repulsion of eq. 18 between spheres, F = K exp[-H (r - D)/D] for r >= D and K
 * inside (D the sum of the radii), of a CustomNonbondedForce with FibreForces::repulsionEnergy(),
 * evaluated by the integrator in one fixed order: a cell list (over the box with a periodic cut-off,
 * over the spheres' extent with a non-periodic one), cells and the pairs in them in index order. OpenMM's CPU kernel for a CustomNonbondedForce hands blocks of pairs to its
 * threads as they come free, so its force sums, and with them a whole run, change in the last bits
 * from one run to the next on more than one thread; these do not. The cut-off semantics are the
 * force's own: NoCutoff (every pair, no periodic image), CutoffNonPeriodic, CutoffPeriodic (the
 * nearest image, rectangular boxes).
 */
class PairRepulsion {
public:
    /** Whether the force is this law and nothing more (no switching function, long-range correction,
     *  interaction groups, computed values or energy-parameter derivatives). */
    static bool matches(const OpenMM::CustomNonbondedForce& force);
    explicit PairRepulsion(const OpenMM::CustomNonbondedForce& force);
    /** Add the forces (kJ/mol/nm) at these positions (nm), with K = lb_repulsion_K, H = lb_repulsion_H
     *  and the rectangular box's sides (nm; used with CutoffPeriodic). */
    void addForces(double K, double H, const OpenMM::Vec3& box, const std::vector<OpenMM::Vec3>& positions,
                   std::vector<OpenMM::Vec3>& forces);
private:
    bool excluded(int a, int b) const;
    void addPair(int a, int b, const OpenMM::Vec3& d, double K, double H, std::vector<OpenMM::Vec3>& forces) const;
    std::vector<int> spheres;             // the particles with on != 0, in index order
    std::vector<double> radius, on;       // per particle
    std::vector<std::vector<int> > exclusions; // per particle, sorted
    int method;                           // CustomNonbondedForce::NonbondedMethod
    double cutoff;
    std::vector<int> cellStart, cellNext; // the cell list: first particle of a cell, next in it (-1: none)
};

} // namespace OpenMMLB

#endif
