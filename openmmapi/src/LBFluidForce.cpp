#include "LBFluidForce.h"
#include "OpenMMLBKernels.h"
#include "internal/LBFluidForceImpl.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <cmath>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

namespace {

void requirePositive(const char* method, const char* parameter, double value, const char* unit) {
    if (!(value > 0.0) || !std::isfinite(value)) {
        stringstream msg;
        msg << "LBFluidForce::" << method << ": " << parameter << " = " << value << " " << unit
            << " is not allowed: it must be a finite number greater than 0";
        throw OpenMMException(msg.str());
    }
}

void requireFinite(const char* method, const char* parameter, const Vec3& v, const char* unit) {
    for (int d = 0; d < 3; d++)
        if (!std::isfinite(v[d])) {
            stringstream msg;
            msg << "LBFluidForce::" << method << ": " << parameter << " = " << v << " " << unit << " must be finite";
            throw OpenMMException(msg.str());
        }
}

} // namespace

LBFluidForce::LBFluidForce(int nx, int ny, int nz, double spacing) : nx(nx), ny(ny), nz(nz), spacing(spacing),
        viscosity(0.893), density(602.2), equilibrium(Quadratic), precision(Double), bodyAcceleration(0, 0, 0) {
    const int n[3] = {nx, ny, nz};
    const char* names[3] = {"nx", "ny", "nz"};
    for (int d = 0; d < 3; d++)
        if (n[d] < 1) {
            stringstream msg;
            msg << "LBFluidForce: " << names[d] << " = " << n[d] << " is not allowed: the grid needs at least 1 node on each axis";
            throw OpenMMException(msg.str());
        }
    requirePositive("LBFluidForce", "spacing", spacing, "nm");
    for (int d = 0; d < 3; d++)
        walls[d] = false;
}

void LBFluidForce::getGridSize(int& nx, int& ny, int& nz) const {
    nx = this->nx;
    ny = this->ny;
    nz = this->nz;
}

long long LBFluidForce::getNumNodes() const {
    return (long long) nx*ny*nz;
}

double LBFluidForce::getSpacing() const {
    return spacing;
}

double LBFluidForce::getRelaxationTime(double stepSize) const {
    if (!(stepSize > 0)) {
        stringstream msg;
        msg << "LBFluidForce.getRelaxationTime: stepSize = " << stepSize << " ps is not allowed: it must be positive";
        throw OpenMMException(msg.str());
    }
    return LBFluidForceImpl::computeTau(*this, stepSize);
}

double LBFluidForce::getViscosity() const {
    return viscosity;
}

void LBFluidForce::setViscosity(double viscosity) {
    requirePositive("setViscosity", "viscosity", viscosity, "nm^2/ps");
    this->viscosity = viscosity;
}

double LBFluidForce::getDensity() const {
    return density;
}

void LBFluidForce::setDensity(double density) {
    requirePositive("setDensity", "density", density, "amu/nm^3");
    this->density = density;
}

LBFluidForce::EquilibriumType LBFluidForce::getEquilibrium() const {
    return equilibrium;
}

void LBFluidForce::setEquilibrium(EquilibriumType type) {
    if (type != Quadratic && type != Linear) {
        stringstream msg;
        msg << "LBFluidForce::setEquilibrium: type = " << (int) type << " is not allowed: use LBFluidForce.Quadratic (0) or LBFluidForce.Linear (1)";
        throw OpenMMException(msg.str());
    }
    equilibrium = type;
}

LBFluidForce::Precision LBFluidForce::getPrecision() const {
    return precision;
}

void LBFluidForce::setPrecision(Precision precision) {
    if (precision != Double && precision != Single) {
        stringstream msg;
        msg << "LBFluidForce::setPrecision: precision = " << (int) precision << " is not allowed: use LBFluidForce.Double (0) or LBFluidForce.Single (1)";
        throw OpenMMException(msg.str());
    }
    this->precision = precision;
}

void LBFluidForce::checkAxis(const char* method, int axis) {
    if (axis < 0 || axis > 2) {
        stringstream msg;
        msg << "LBFluidForce::" << method << ": axis = " << axis << " is not allowed: use 0 (x), 1 (y) or 2 (z)";
        throw OpenMMException(msg.str());
    }
}

void LBFluidForce::setWalls(int axis, const Vec3& lowVelocity, const Vec3& highVelocity) {
    checkAxis("setWalls", axis);
    requireFinite("setWalls", "lowVelocity", lowVelocity, "nm/ps");
    requireFinite("setWalls", "highVelocity", highVelocity, "nm/ps");
    const char* axisNames = "xyz";
    if (lowVelocity[axis] != 0.0 || highVelocity[axis] != 0.0) {
        stringstream msg;
        msg << "LBFluidForce::setWalls: the walls on axis " << axis << " (" << axisNames[axis] << ") have velocities "
            << lowVelocity << " and " << highVelocity << " nm/ps; walls may only move tangentially, so component "
            << axis << " must be 0";
        throw OpenMMException(msg.str());
    }
    walls[axis] = true;
    wallLow[axis] = lowVelocity;
    wallHigh[axis] = highVelocity;
}

void LBFluidForce::removeWalls(int axis) {
    checkAxis("removeWalls", axis);
    walls[axis] = false;
    wallLow[axis] = wallHigh[axis] = Vec3();
}

bool LBFluidForce::hasWalls(int axis) const {
    checkAxis("hasWalls", axis);
    return walls[axis];
}

void LBFluidForce::getWallVelocities(int axis, Vec3& lowVelocity, Vec3& highVelocity) const {
    checkAxis("getWallVelocities", axis);
    lowVelocity = wallLow[axis];
    highVelocity = wallHigh[axis];
}

Vec3 LBFluidForce::getBodyAcceleration() const {
    return bodyAcceleration;
}

void LBFluidForce::setBodyAcceleration(const Vec3& acceleration) {
    requireFinite("setBodyAcceleration", "acceleration", acceleration, "nm/ps^2");
    bodyAcceleration = acceleration;
}

int LBFluidForce::addSphere(int particle, double radius) {
    if (particle < 0) {
        stringstream msg;
        msg << "LBFluidForce::addSphere: particle = " << particle << " is not allowed: it must be a particle index (0 or more)";
        throw OpenMMException(msg.str());
    }
    requirePositive("addSphere", "radius", radius, "nm");
    for (int p : sphereParticles)
        if (p == particle) {
            stringstream msg;
            msg << "LBFluidForce::addSphere: particle " << particle << " is already a sphere";
            throw OpenMMException(msg.str());
        }
    sphereParticles.push_back(particle);
    sphereRadii.push_back(radius);
    return sphereParticles.size()-1;
}

int LBFluidForce::getNumSpheres() const {
    return sphereParticles.size();
}

void LBFluidForce::getSphereParameters(int index, int& particle, double& radius) const {
    if (index < 0 || index >= getNumSpheres()) {
        stringstream msg;
        msg << "LBFluidForce::getSphereParameters: index = " << index << " is out of range 0.." << getNumSpheres()-1;
        throw OpenMMException(msg.str());
    }
    particle = sphereParticles[index];
    radius = sphereRadii[index];
}

// The fluid state lives in the kernel of this force's impl in the Context.
CalcLBFluidForceKernel& LBFluidForce::fluidKernel(Context& context) const {
    return dynamic_cast<LBFluidForceImpl&>(getImplInContext(context)).getKernel().getAs<CalcLBFluidForceKernel>();
}

void LBFluidForce::getVelocityField(Context& context, vector<Vec3>& velocities) const {
    fluidKernel(context).getVelocityField(getContextImpl(context), velocities);
}

void LBFluidForce::getDensityField(Context& context, vector<double>& densities) const {
    fluidKernel(context).getDensityField(getContextImpl(context), densities);
}

void LBFluidForce::setVelocityField(Context& context, const vector<Vec3>& velocities) {
    if ((long long) velocities.size() != getNumNodes()) {
        stringstream msg;
        msg << "LBFluidForce::setVelocityField: " << velocities.size() << " velocities given; the grid has "
            << nx << "*" << ny << "*" << nz << " = " << getNumNodes() << " nodes";
        throw OpenMMException(msg.str());
    }
    for (const Vec3& v : velocities)
        requireFinite("setVelocityField", "velocity", v, "nm/ps");
    fluidKernel(context).setVelocityField(getContextImpl(context), velocities);
}

void LBFluidForce::getSolidField(Context& context, vector<int>& owners) const {
    fluidKernel(context).getSolidField(getContextImpl(context), owners);
}

void LBFluidForce::getSphereTorques(Context& context, vector<Vec3>& torques) const {
    fluidKernel(context).getSphereTorques(getContextImpl(context), torques);
}

void LBFluidForce::getWallForces(Context& context, vector<Vec3>& forces) const {
    fluidKernel(context).getWallForces(getContextImpl(context), forces);
}

void LBFluidForce::getParticleStresslets(Context& context, vector<double>& stresslets, vector<Vec3>& linkForces) const {
    fluidKernel(context).getParticleStresslets(getContextImpl(context), stresslets, linkForces);
}

void LBFluidForce::createFluidState(Context& context, ostream& stream) const {
    fluidKernel(context).createFluidState(getContextImpl(context), stream);
}

void LBFluidForce::loadFluidState(Context& context, istream& stream) {
    fluidKernel(context).loadFluidState(getContextImpl(context), stream);
}

string LBFluidForce::getKernelVariant(Context& context) const {
    return fluidKernel(context).getKernelVariant(getContextImpl(context));
}

double LBFluidForce::getTotalMass(Context& context) const {
    double mass;
    Vec3 momentum;
    fluidKernel(context).getTotals(getContextImpl(context), mass, momentum);
    return mass;
}

Vec3 LBFluidForce::getTotalMomentum(Context& context) const {
    double mass;
    Vec3 momentum;
    fluidKernel(context).getTotals(getContextImpl(context), mass, momentum);
    return momentum;
}

void LBFluidForce::updateParametersInContext(Context& context) {
    dynamic_cast<LBFluidForceImpl&>(getImplInContext(context)).updateParametersInContext(getContextImpl(context));
}

ForceImpl* LBFluidForce::createImpl() const {
    return new LBFluidForceImpl(*this);
}
