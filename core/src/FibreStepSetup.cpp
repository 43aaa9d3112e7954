/* The integrator's kernel, its set-up: the particles, fibres and substeps of a Context, and the explicit forces. */

#include "openmmlb/CoreKernels.h"
#include "openmmlb/CheckpointIO.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "internal/LBFluidForceImpl.h"
#include "FibreForces.h"
#include "openmm/CustomBondForce.h"
#include "openmm/CustomCompoundBondForce.h"
#include "openmm/CustomExternalForce.h"
#include "openmm/CustomNonbondedForce.h"
#include "openmm/HarmonicBondForce.h"
#include <algorithm>
#include <cmath>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

void CoreIntegrateFibreStepKernel::initialize(ContextImpl& context, const System& system, const FibreIntegrator& integrator,
                                                const LBFluidForce* fluidForce) {
    const int numParticles = system.getNumParticles();
    masses.resize(numParticles);
    radii.assign(numParticles, 0.0);
    particleFibre.assign(numParticles, -1);
    angularVelocities.assign(numParticles, Vec3());
    tolerance = integrator.getConstraintTolerance();
    for (int i = 0; i < numParticles; i++) {
        masses[i] = system.getParticleMass(i);
        if (!(masses[i] >= 0) || !isfinite(masses[i])) {
            stringstream msg;
            msg << "FibreIntegrator: particle " << i << " has mass " << masses[i] << " amu; a mass must be finite and 0 (fixed) or more";
            throw OpenMMException(msg.str());
        }
    }
    fluid = NULL;
    if (fluidForce != NULL) {
        for (ForceImpl* impl : context.getForceImpls()) {
            LBFluidForceImpl* fluidImpl = dynamic_cast<LBFluidForceImpl*>(impl);
            if (fluidImpl != NULL && &fluidImpl->getOwner() == fluidForce) {
                fluidKernel = fluidImpl->getKernel();
                fluid = fluidKernel.getAs<CalcLBFluidForceKernel>().getCoupling();
            }
        }
        if (fluid == NULL)
            throw OpenMMException("FibreIntegrator: the LBFluidForce of the System has no kernel in this Context");
        for (int s = 0; s < fluidForce->getNumSpheres(); s++) {
            int particle;
            double radius;
            fluidForce->getSphereParameters(s, particle, radius);
            radii[particle] = radius;
            // a free sphere far lighter than the fluid it displaces has a meaningless (or infinite) inverse mass
            const double displaced = fluidForce->getDensity()*4.0/3.0*M_PI*radius*radius*radius, lightest = 1e-6*displaced;
            if (masses[particle] != 0.0 && masses[particle] < lightest) {
                stringstream msg;
                msg << "FibreIntegrator: sphere " << s << " (particle " << particle << ", radius " << radius << " nm) has mass "
                    << masses[particle] << " amu, less than 1e-6 of the " << displaced << " amu of fluid it displaces; give it a mass "
                    << "of at least " << lightest << " amu (or 0 for a fixed sphere)";
                throw OpenMMException(msg.str());
            }
        }
    }
    vector<char> coupled(numParticles, 0);
    for (int i = 0; i < numParticles; i++)
        coupled[i] = (radii[i] != 0.0);
    this->fluidForce = fluidForce;
    fibres.clear();
    for (int f = 0; f < integrator.getNumFibres(); f++) {
        Fibre fibre;
        fibre.particles = integrator.getFibreParticles(f);
        fibre.rigid = integrator.getFibreRigid(f);
        fibre.torsionalStiffness = integrator.getFibreTorsionalStiffness(f);
        fibre.twist.assign(fibre.particles.size()-1, 0.0);
        fibre.angularMomentumKnown = false;
        const vector<double>& given = integrator.getFibreRadii(f);
        for (size_t i = 0; i < fibre.particles.size(); i++) {
            const int p = fibre.particles[i];
            if (p >= numParticles) {
                stringstream msg;
                msg << "FibreIntegrator: fibre " << f << " names particle " << p << ", but the System has " << numParticles << " particles";
                throw OpenMMException(msg.str());
            }
            if (masses[p] == 0.0) {
                stringstream msg;
                msg << "FibreIntegrator: particle " << p << " of fibre " << f << " is massless; fibre spheres need a mass";
                throw OpenMMException(msg.str());
            }
            if (!given.empty()) {
                if (radii[p] != 0.0 && fabs(radii[p] - given[i]) > 1e-12*given[i]) {
                    stringstream msg;
                    msg << "FibreIntegrator: fibre " << f << " gives particle " << p << " radius " << given[i]
                        << " nm, but its sphere in the LBFluidForce has radius " << radii[p] << " nm";
                    throw OpenMMException(msg.str());
                }
                radii[p] = given[i];
            }
            if (radii[p] == 0.0) {
                stringstream msg;
                msg << "FibreIntegrator: particle " << p << " of fibre " << f
                    << " has no radius: make it a sphere with LBFluidForce.addSphere, or give radii to addFibre";
                throw OpenMMException(msg.str());
            }
            fibre.radii.push_back(radii[p]);
            particleFibre[p] = f;
            if (fluid != NULL && coupled[p] != coupled[fibre.particles[0]]) {
                stringstream msg;
                msg << "FibreIntegrator: fibre " << f << " has particle " << fibre.particles[0] << (coupled[fibre.particles[0]] ? "" : " not")
                    << " in the LBFluidForce but particle " << p << (coupled[p] ? "" : " not") << "; a fibre's spheres must all be "
                    << "coupled to the fluid (LBFluidForce.addSphere) or all dry";
                throw OpenMMException(msg.str());
            }
        }
        fibres.push_back(fibre);
    }
    // Substeps: each flexible fibre's stiffest elastic mode, estimated for a chain of spheres of mass m,
    // moment of inertia I = (2/5) m a^2 and bond length D (docs/method.md, "Stiff fibres"):
    //   zig-zag bending  omega_b^2 = 16 kb/(D^2 m)  (kb = EI/D of eqs. 2-5),
    //   alternating twist omega_t^2 = 4 k_t/I      (k_t of eq. 6).
    // Automatic k makes omega h <= 1 with h = dt/k (leap-frog is stable below 2).
    const int groups = integrator.getIntegrationForceGroups();
    findBendingConstants(system, groups);
    const double dt = integrator.getStepSize();
    substeps = 1;
    direct.clear();
    for (int f = 0; f < (int) fibres.size(); f++) {
        Fibre& fibre = fibres[f];
        fibre.modeFrequency = 0;
        fibre.substeps = 1;
        if (fibre.rigid)
            continue;
        double mass = masses[fibre.particles[0]], inertia = sphereInertia(mass, fibre.radii[0]), bond = 1e300;
        for (size_t i = 0; i < fibre.particles.size(); i++) {
            const double m = masses[fibre.particles[i]];
            mass = min(mass, m);
            inertia = min(inertia, sphereInertia(m, fibre.radii[i]));
            if (i > 0)
                bond = min(bond, fibre.radii[i-1] + fibre.radii[i]);
        }
        const double bending = 16*fibre.bendingConstant/(bond*bond*mass);
        const double torsion = 4*fibre.torsionalStiffness/inertia;
        fibre.modeFrequency = sqrt(max(bending, torsion));
        const int requested = integrator.getFibreSubsteps(f);
        fibre.substeps = (requested > 0 ? requested : max(1, (int) ceil(fibre.modeFrequency*dt*(1 - 1e-12))));
        substeps = max(substeps, fibre.substeps);
    }
    if (substeps > 1) {
        // A bending force evaluated once per LB step would not be sub-cycled: refuse it.
        const int inner = groups & integrator.getSubstepForceGroups();
        for (int i = 0; i < system.getNumForces(); i++) {
            const CustomCompoundBondForce* force = dynamic_cast<const CustomCompoundBondForce*>(&system.getForce(i));
            const int bit = 1 << system.getForce(i).getForceGroup();
            if (force != NULL && (groups & bit) != 0 && (inner & bit) == 0 && force->getNumParticlesPerBond() == 3 &&
                    (force->getEnergyFunction() == FibreForces::bendingEnergy(false) || force->getEnergyFunction() == FibreForces::bendingEnergy(true))) {
                stringstream msg;
                msg << "FibreIntegrator: the fibres take " << substeps << " substeps per LB step, but the bending force '" << force->getName()
                    << "' is in force group " << force->getForceGroup() << ", which setSubstepForceGroups (" << integrator.getSubstepForceGroups()
                    << ") does not evaluate at every substep; include its group";
                throw OpenMMException(msg.str());
            }
        }
    }
}

const CoreIntegrateFibreStepKernel::DirectForces* CoreIntegrateFibreStepKernel::directForces(ContextImpl& context, int groups) {
    auto known = direct.find(groups);
    if (known != direct.end())
        return known->second.first ? &known->second.second : NULL;
    pair<bool, DirectForces>& entry = direct[groups];
    entry.first = false;
    for (ForceImpl* impl : context.getForceImpls()) {
        const Force& force = impl->getOwner();
        if (&force == fluidForce || (groups & (1 << force.getForceGroup())) == 0)
            continue;
        const CustomCompoundBondForce* compound = dynamic_cast<const CustomCompoundBondForce*>(&force);
        const CustomBondForce* bond = dynamic_cast<const CustomBondForce*>(&force);
        const CustomExternalForce* external = dynamic_cast<const CustomExternalForce*>(&force);
        const CustomNonbondedForce* nonbonded = dynamic_cast<const CustomNonbondedForce*>(&force);
        if ((compound != NULL && compound->getNumEnergyParameterDerivatives() == 0) ||
                (bond != NULL && bond->getNumEnergyParameterDerivatives() == 0) ||
                external != NULL || dynamic_cast<const HarmonicBondForce*>(&force) != NULL)
            entry.second.impls.push_back(impl);
        else if (nonbonded != NULL && PairRepulsion::matches(*nonbonded))
            entry.second.repulsions.push_back(make_shared<PairRepulsion>(*nonbonded));
        else {
            entry.second = DirectForces();
            return NULL;
        }
    }
    // virtual sites would need the platform's force distribution
    const System& system = context.getSystem();
    const bool any = !entry.second.impls.empty() || !entry.second.repulsions.empty();
    for (int i = 0; i < system.getNumParticles() && any; i++)
        if (system.isVirtualSite(i)) {
            entry.second = DirectForces();
            return NULL;
        }
    entry.first = true;
    return &entry.second;
}

void CoreIntegrateFibreStepKernel::findBendingConstants(const System& system, int groups) {
    const string straight = FibreForces::bendingEnergy(false), curved = FibreForces::bendingEnergy(true);
    for (int i = 0; i < system.getNumForces(); i++) {
        const CustomCompoundBondForce* force = dynamic_cast<const CustomCompoundBondForce*>(&system.getForce(i));
        if (force == NULL || force->getNumParticlesPerBond() != 3 || (groups & (1 << force->getForceGroup())) == 0)
            continue;
        if (force->getEnergyFunction() != straight && force->getEnergyFunction() != curved)
            continue;
        int kb = -1;
        for (int k = 0; k < force->getNumPerBondParameters(); k++)
            if (force->getPerBondParameterName(k) == "kb")
                kb = k;
        if (kb < 0)
            continue;
        vector<int> particles;
        vector<double> parameters;
        for (int b = 0; b < force->getNumBonds(); b++) {
            force->getBondParameters(b, particles, parameters);
            const int f = particleFibre[particles[0]];
            if (f >= 0 && particleFibre[particles[1]] == f && particleFibre[particles[2]] == f)
                fibres[f].bendingConstant = max(fibres[f].bendingConstant, fabs(parameters[kb]));
        }
    }
}

void CoreIntegrateFibreStepKernel::computeForces(ContextImpl& context, int groups) {
    // Only the fluid in these groups (its forces come from collide()): zero forces, on any platform
    // without a force pass.
    bool others = false;
    for (ForceImpl* impl : context.getForceImpls())
        others |= (&impl->getOwner() != fluidForce && (groups & (1 << impl->getOwner().getForceGroup())) != 0);
    if (!others) {
        vector<Vec3>& forces = *seam->particles(context).forces;
        fill(forces.begin(), forces.end(), Vec3());
        return;
    }
    const DirectForces* inPlace = seam->directForces() ? directForces(context, groups) : NULL;
    if (inPlace != NULL) {
        // What ContextImpl::calcForcesAndEnergy does for these forces on the Reference and CPU platforms: clear
        // the forces, let each add its own. With none (only the fluid acts: its forces come from
        // collide()) there is nothing more to do.
        const ParticleArrays particles = seam->particles(context);
        vector<Vec3>& forces = *particles.forces;
        fill(forces.begin(), forces.end(), Vec3());
        if (!inPlace->impls.empty() || !inPlace->repulsions.empty())
            context.updateContextState();
        for (ForceImpl* impl : inPlace->impls)
            impl->calcForcesAndEnergy(context, true, false, groups);
        if (!inPlace->repulsions.empty()) {
            Vec3 a, b, c;
            context.getPeriodicBoxVectors(a, b, c);
            if (a[1] != 0 || a[2] != 0 || b[0] != 0 || b[2] != 0 || c[0] != 0 || c[1] != 0)
                throw OpenMMException("FibreIntegrator: the pair repulsion (eq. 18) needs a rectangular periodic box; this "
                                      "Context's box vectors have off-diagonal components");
            const double K = context.getParameter("lb_repulsion_K"), H = context.getParameter("lb_repulsion_H");
            for (const shared_ptr<PairRepulsion>& repulsion : inPlace->repulsions)
                repulsion->addForces(K, H, Vec3(a[0], b[1], c[2]), *particles.positions, forces);
        }
        return;
    }
    context.updateContextState();
    // the fluid's Force reports the hydrodynamic forces of the last step to OpenMM's getState; here
    // they would be counted twice (collide() gives them), so it is silent for this pass
    struct Silenced {
        FluidCoupling* fluid;
        Silenced(FluidCoupling* fluid) : fluid(fluid) {
            if (fluid != NULL)
                fluid->setForcesReported(false);
        }
        ~Silenced() {
            if (fluid != NULL)
                fluid->setForcesReported(true);
        }
    } silenced(fluid);
    seam->beforeForcePass(context);
    context.calcForcesAndEnergy(true, false, groups);
    seam->afterForcePass(context);
}

