#include "LBFluidForceProxy.h"
#include "FibreIntegrator.h"
#include "LBFluidForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

/** The version of a node, which must lie in [1, newest]. */
static int checkVersion(const char* type, const SerializationNode& node, int newest) {
    const int version = node.getIntProperty("version");
    if (version < 1 || version > newest) {
        stringstream msg;
        msg << type << ": unsupported serialization version " << version << " (this build reads versions 1 to " << newest << ")";
        throw OpenMMException(msg.str());
    }
    return version;
}

static void setVec3(SerializationNode& node, const Vec3& v) {
    node.setDoubleProperty("x", v[0]).setDoubleProperty("y", v[1]).setDoubleProperty("z", v[2]);
}

static Vec3 getVec3(const SerializationNode& node) {
    return Vec3(node.getDoubleProperty("x"), node.getDoubleProperty("y"), node.getDoubleProperty("z"));
}

LBFluidForceProxy::LBFluidForceProxy() : SerializationProxy("LBFluidForce") {
}

// Version 2 adds the precision (version 1 is read as double precision).
void LBFluidForceProxy::serialize(const void* object, SerializationNode& node) const {
    node.setIntProperty("version", 2);
    const LBFluidForce& force = *reinterpret_cast<const LBFluidForce*>(object);
    int nx, ny, nz;
    force.getGridSize(nx, ny, nz);
    node.setIntProperty("nx", nx).setIntProperty("ny", ny).setIntProperty("nz", nz);
    node.setDoubleProperty("spacing", force.getSpacing());
    node.setDoubleProperty("viscosity", force.getViscosity());
    node.setDoubleProperty("density", force.getDensity());
    node.setIntProperty("equilibrium", (int) force.getEquilibrium());
    node.setIntProperty("precision", (int) force.getPrecision());
    node.setIntProperty("forceGroup", force.getForceGroup());
    node.setStringProperty("name", force.getName());
    setVec3(node.createChildNode("BodyAcceleration"), force.getBodyAcceleration());
    SerializationNode& spheres = node.createChildNode("Spheres");
    for (int i = 0; i < force.getNumSpheres(); i++) {
        int particle;
        double radius;
        force.getSphereParameters(i, particle, radius);
        spheres.createChildNode("Sphere").setIntProperty("particle", particle).setDoubleProperty("radius", radius);
    }
    SerializationNode& walls = node.createChildNode("Walls");
    for (int axis = 0; axis < 3; axis++)
        if (force.hasWalls(axis)) {
            Vec3 low, high;
            force.getWallVelocities(axis, low, high);
            SerializationNode& wall = walls.createChildNode("Wall").setIntProperty("axis", axis);
            setVec3(wall.createChildNode("Low"), low);
            setVec3(wall.createChildNode("High"), high);
        }
}

void* LBFluidForceProxy::deserialize(const SerializationNode& node) const {
    const int version = checkVersion("LBFluidForce", node, 2);
    LBFluidForce* force = new LBFluidForce(node.getIntProperty("nx"), node.getIntProperty("ny"), node.getIntProperty("nz"),
                                           node.getDoubleProperty("spacing"));
    try {
        force->setViscosity(node.getDoubleProperty("viscosity"));
        force->setDensity(node.getDoubleProperty("density"));
        force->setEquilibrium((LBFluidForce::EquilibriumType) node.getIntProperty("equilibrium"));
        if (version >= 2)
            force->setPrecision((LBFluidForce::Precision) node.getIntProperty("precision"));
        force->setForceGroup(node.getIntProperty("forceGroup", 0));
        force->setName(node.getStringProperty("name", force->getName()));
        force->setBodyAcceleration(getVec3(node.getChildNode("BodyAcceleration")));
        for (const SerializationNode& sphere : node.getChildNode("Spheres").getChildren())
            force->addSphere(sphere.getIntProperty("particle"), sphere.getDoubleProperty("radius"));
        for (const SerializationNode& wall : node.getChildNode("Walls").getChildren())
            force->setWalls(wall.getIntProperty("axis"), getVec3(wall.getChildNode("Low")), getVec3(wall.getChildNode("High")));
    }
    catch (...) {
        delete force;
        throw;
    }
    return force;
}

FibreIntegratorProxy::FibreIntegratorProxy() : SerializationProxy("FibreIntegrator") {
}

// Version 2 adds the substeps of each fibre and the substep force groups, version 3 the recovery interval.
void FibreIntegratorProxy::serialize(const void* object, SerializationNode& node) const {
    node.setIntProperty("version", 3);
    const FibreIntegrator& integrator = *reinterpret_cast<const FibreIntegrator*>(object);
    node.setDoubleProperty("stepSize", integrator.getStepSize());
    node.setDoubleProperty("constraintTolerance", integrator.getConstraintTolerance());
    node.setIntProperty("integrationForceGroups", integrator.getIntegrationForceGroups());
    node.setIntProperty("substepForceGroups", integrator.getSubstepForceGroups());
    node.setIntProperty("recoveryInterval", integrator.getRecoveryInterval());
    SerializationNode& fibres = node.createChildNode("Fibres");
    for (int f = 0; f < integrator.getNumFibres(); f++) {
        SerializationNode& fibre = fibres.createChildNode("Fibre");
        fibre.setIntProperty("rigid", integrator.getFibreRigid(f) ? 1 : 0);
        fibre.setDoubleProperty("torsionalStiffness", integrator.getFibreTorsionalStiffness(f));
        fibre.setIntProperty("substeps", integrator.getFibreSubsteps(f));
        const vector<int>& particles = integrator.getFibreParticles(f);
        const vector<double>& radii = integrator.getFibreRadii(f);
        for (size_t i = 0; i < particles.size(); i++) {
            SerializationNode& sphere = fibre.createChildNode("Sphere").setIntProperty("particle", particles[i]);
            if (!radii.empty())
                sphere.setDoubleProperty("radius", radii[i]);
        }
    }
}

void* FibreIntegratorProxy::deserialize(const SerializationNode& node) const {
    checkVersion("FibreIntegrator", node, 3);
    FibreIntegrator* integrator = new FibreIntegrator(node.getDoubleProperty("stepSize"));
    integrator->setConstraintTolerance(node.getDoubleProperty("constraintTolerance"));
    try {
        integrator->setIntegrationForceGroups(node.getIntProperty("integrationForceGroups", 0xFFFFFFFF));
        integrator->setSubstepForceGroups(node.getIntProperty("substepForceGroups", -1));
        integrator->setRecoveryInterval(node.getIntProperty("recoveryInterval", 100));
        for (const SerializationNode& fibre : node.getChildNode("Fibres").getChildren()) {
            vector<int> particles;
            vector<double> radii;
            for (const SerializationNode& sphere : fibre.getChildren()) {
                particles.push_back(sphere.getIntProperty("particle"));
                if (sphere.hasProperty("radius"))
                    radii.push_back(sphere.getDoubleProperty("radius"));
            }
            const int index = integrator->addFibre(particles, radii);
            integrator->setFibreRigid(index, fibre.getIntProperty("rigid") != 0);
            integrator->setFibreTorsionalStiffness(index, fibre.getDoubleProperty("torsionalStiffness"));
            integrator->setFibreSubsteps(index, fibre.getIntProperty("substeps", 0));
        }
    }
    catch (...) {
        delete integrator;
        throw;
    }
    return integrator;
}

// Registered when the library is loaded, so XmlSerializer knows our types.
extern "C" __attribute__((constructor)) void registerOpenMMLBSerializationProxies() {
    SerializationProxy::registerProxy(typeid(LBFluidForce), new LBFluidForceProxy());
    SerializationProxy::registerProxy(typeid(FibreIntegrator), new FibreIntegratorProxy());
}
