%module(package="openmmlb") core

%import(module="openmm") "swig/OpenMMSwigHeaders.i"
%include "swig/typemaps.i"
%include "std_string.i"
%include "std_vector.i"

%{
#include "OpenMMLB.h"
#include "OpenMM.h"
#include "openmm/RPMDIntegrator.h"
#include "openmm/RPMDMonteCarloBarostat.h"
#include "openmm/DrudeForce.h"
#include "openmm/DrudeLangevinIntegrator.h"
#include "openmm/DrudeNoseHooverIntegrator.h"
#include "openmm/DrudeSCFIntegrator.h"
#include "openmm/amoebaKernels.h"
#include <chrono>
#include <cstring>
namespace OpenMMLB {
/* A Python exception is already set (a signal's, e.g. KeyboardInterrupt); the wrapper returns NULL. */
struct PythonErrorSet {};
}
// typemaps.i spells OpenMM types without their namespace, as OpenMM's own wrapper does,
// and reads numpy arrays directly, as there.
using namespace OpenMM;
#include <sstream>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
static bool isNumpyAvailable() {
    return true;
}
%}

%init %{
    import_array();
%}

/* help() shows the C++ doc comments (made by python/make_docstrings.py). */
%include "docstrings.i"

/* Units, the way OpenMM takes them: a plain number in OpenMM's units, or an openmm.unit Quantity of
   a compatible unit (python/openmmlb/units.py). */
%pythonbegin %{
from . import units as _units
%}
%define UNITS(method, code)
%pythonprepend method %{
    code
%}
%enddef
UNITS(OpenMMLB::LBFluidForce::LBFluidForce, spacing = _units.strip(spacing, _units.NANOMETER, "LBFluidForce: spacing"))
UNITS(OpenMMLB::LBFluidForce::setViscosity, viscosity = _units.strip(viscosity, _units.VISCOSITY, "LBFluidForce.setViscosity: viscosity"))
UNITS(OpenMMLB::LBFluidForce::setDensity, density = _units.strip(density, _units.DENSITY, "LBFluidForce.setDensity: density"))
UNITS(OpenMMLB::LBFluidForce::setWalls, lowVelocity = _units.strip(lowVelocity, _units.VELOCITY, "LBFluidForce.setWalls: lowVelocity"); highVelocity = _units.strip(highVelocity, _units.VELOCITY, "LBFluidForce.setWalls: highVelocity"))
UNITS(OpenMMLB::LBFluidForce::setBodyAcceleration, acceleration = _units.strip(acceleration, _units.ACCELERATION, "LBFluidForce.setBodyAcceleration: acceleration"))
UNITS(OpenMMLB::LBFluidForce::getRelaxationTime, stepSize = _units.strip(stepSize, _units.PICOSECOND, "LBFluidForce.getRelaxationTime: stepSize"))
UNITS(OpenMMLB::LBFluidForce::addSphere, radius = _units.strip(radius, _units.NANOMETER, "LBFluidForce.addSphere: radius"))
UNITS(OpenMMLB::FibreIntegrator::FibreIntegrator, stepSize = _units.strip(stepSize, _units.PICOSECOND, "FibreIntegrator: stepSize"))
UNITS(OpenMMLB::FibreIntegrator::addFibre, args = args[:1] + tuple(_units.strip(r, _units.NANOMETER, "FibreIntegrator.addFibre: radii") for r in args[1:]))
UNITS(OpenMMLB::FibreIntegrator::setFibreTorsionalStiffness, stiffness = _units.strip(stiffness, _units.TORSIONAL_STIFFNESS, "FibreIntegrator.setFibreTorsionalStiffness: stiffness"))

/* Every C++ exception becomes openmm.OpenMMException, as in OpenMM's own wrappers. */
%exception {
    try {
        $action
    } catch (std::exception& e) {
        PyObject* mm = PyImport_AddModule("openmm");
        PyObject* openmm_exception = PyObject_GetAttrString(mm, "OpenMMException");
        PyErr_SetString(openmm_exception, const_cast<char*>(e.what()));
        Py_DECREF(openmm_exception);
        return NULL;
    }
}

/* A Python sequence of ints as const std::vector<int>&. */
%typemap(in) const std::vector<int>& (std::vector<int> temp) {
    PyObject* seq = PySequence_Fast($input, "expected a sequence of particle indices");
    if (seq == NULL)
        SWIG_fail;
    for (Py_ssize_t i = 0; i < PySequence_Fast_GET_SIZE(seq); i++) {
        long value = PyLong_AsLong(PySequence_Fast_GET_ITEM(seq, i));
        if (PyErr_Occurred()) {
            Py_DECREF(seq);
            SWIG_fail;
        }
        temp.push_back((int) value);
    }
    Py_DECREF(seq);
    $1 = &temp;
}
%typemap(typecheck, precedence=SWIG_TYPECHECK_INT32_ARRAY) const std::vector<int>& {
    $1 = PySequence_Check($input) ? 1 : 0;
}

%pythoncode %{
def _typed_clone(obj, cls):
    """A copy through XmlSerializer that keeps our class (OpenMM's __copy__ would return a bare base wrapper)."""
    import openmm
    clone = openmm.XmlSerializer.clone(obj)
    typed = cls._cast(clone)
    clone.thisown = False  # the typed wrapper owns the new object from now on
    typed.thisown = True
    return typed
%}

namespace OpenMMLB {

using OpenMM::Vec3;

class LBFluidForce : public OpenMM::Force {
public:
    enum EquilibriumType {Quadratic = 0, Linear = 1};
    enum Precision {Double = 0, Single = 1};
    LBFluidForce(int nx, int ny, int nz, double spacing);
    %apply int& OUTPUT {int& nx};
    %apply int& OUTPUT {int& ny};
    %apply int& OUTPUT {int& nz};
    void getGridSize(int& nx, int& ny, int& nz) const;
    %clear int& nx;
    %clear int& ny;
    %clear int& nz;
    long long getNumNodes() const;
    double getSpacing() const;
    double getViscosity() const;
    void setViscosity(double viscosity);
    double getRelaxationTime(double stepSize) const;
    double getDensity() const;
    void setDensity(double density);
    EquilibriumType getEquilibrium() const;
    void setEquilibrium(EquilibriumType type);
    Precision getPrecision() const;
    void setPrecision(Precision precision);
    void setWalls(int axis, const Vec3& lowVelocity, const Vec3& highVelocity);
    void removeWalls(int axis);
    bool hasWalls(int axis) const;
    %apply Vec3& OUTPUT {Vec3& lowVelocity};
    %apply Vec3& OUTPUT {Vec3& highVelocity};
    void getWallVelocities(int axis, Vec3& lowVelocity, Vec3& highVelocity) const;
    %clear Vec3& lowVelocity;
    %clear Vec3& highVelocity;
    Vec3 getBodyAcceleration() const;
    void setBodyAcceleration(const Vec3& acceleration);
    int addSphere(int particle, double radius);
    int getNumSpheres() const;
    %apply int& OUTPUT {int& particle};
    %apply double& OUTPUT {double& radius};
    void getSphereParameters(int index, int& particle, double& radius) const;
    %clear int& particle;
    %clear double& radius;
    void getSphereTorques(OpenMM::Context& context, std::vector<Vec3>& torques) const;
    std::string getKernelVariant(OpenMM::Context& context) const;
    double getTotalMass(OpenMM::Context& context) const;
    Vec3 getTotalMomentum(OpenMM::Context& context) const;
    void updateParametersInContext(OpenMM::Context& context);
    bool usesPeriodicBoundaryConditions() const;

    %extend {
        static OpenMMLB::LBFluidForce& _cast(OpenMM::Force& force) {
            OpenMMLB::LBFluidForce* f = dynamic_cast<OpenMMLB::LBFluidForce*>(&force);
            if (f == NULL)
                throw OpenMM::OpenMMException("LBFluidForce.cast: the Force is not an LBFluidForce");
            return *f;
        }
        static bool isinstance(OpenMM::Force& force) {
            return (dynamic_cast<OpenMMLB::LBFluidForce*>(&force) != NULL);
        }
        /* Raw fields as bytes of float64; the Python methods below turn them into numpy arrays. */
        PyObject* _velocityFieldBytes(OpenMM::Context& context) const {
            std::vector<OpenMM::Vec3> v;
            self->getVelocityField(context, v);
            return PyBytes_FromStringAndSize((const char*) v.data(), (Py_ssize_t) (v.size()*sizeof(OpenMM::Vec3)));
        }
        PyObject* _wallForceBytes(OpenMM::Context& context) const {
            std::vector<OpenMM::Vec3> f;
            self->getWallForces(context, f);
            return PyBytes_FromStringAndSize((const char*) f.data(), (Py_ssize_t) (f.size()*sizeof(OpenMM::Vec3)));
        }
        PyObject* _stressletBytes(OpenMM::Context& context) const {
            // per sphere: the 9 stresslet components, then the 3 of its link force
            std::vector<double> S;
            std::vector<OpenMM::Vec3> F;
            self->getParticleStresslets(context, S, F);
            std::vector<double> out(12*F.size());
            for (size_t s = 0; s < F.size(); s++) {
                for (int k = 0; k < 9; k++)
                    out[12*s+k] = S[9*s+k];
                for (int d = 0; d < 3; d++)
                    out[12*s+9+d] = F[s][d];
            }
            return PyBytes_FromStringAndSize((const char*) out.data(), (Py_ssize_t) (out.size()*sizeof(double)));
        }
        PyObject* _densityFieldBytes(OpenMM::Context& context) const {
            std::vector<double> rho;
            self->getDensityField(context, rho);
            return PyBytes_FromStringAndSize((const char*) rho.data(), (Py_ssize_t) (rho.size()*sizeof(double)));
        }
        PyObject* _solidFieldBytes(OpenMM::Context& context) const {
            std::vector<int> owners;
            self->getSolidField(context, owners);
            return PyBytes_FromStringAndSize((const char*) owners.data(), (Py_ssize_t) (owners.size()*sizeof(int)));
        }
        /* The fluid's state as bytes, readable by loadFluidState on any platform. */
        PyObject* createFluidState(OpenMM::Context& context) const {
            std::stringstream stream;
            self->createFluidState(context, stream);
            const std::string data = stream.str();
            return PyBytes_FromStringAndSize(data.data(), (Py_ssize_t) data.size());
        }
        void loadFluidState(OpenMM::Context& context, PyObject* data) {
            char* buffer;
            Py_ssize_t length;
            if (!PyBytes_Check(data) || PyBytes_AsStringAndSize(data, &buffer, &length) != 0) {
                PyErr_Clear();
                throw OpenMM::OpenMMException("LBFluidForce.loadFluidState: expected the bytes createFluidState returned");
            }
            std::stringstream stream(std::string(buffer, (size_t) length));
            self->loadFluidState(context, stream);
        }
        void _setVelocityFieldBytes(OpenMM::Context& context, PyObject* data) {
            char* buffer;
            Py_ssize_t length;
            if (PyBytes_AsStringAndSize(data, &buffer, &length) != 0)
                throw OpenMM::OpenMMException("LBFluidForce.setVelocityField: expected bytes");
            std::vector<OpenMM::Vec3> v(length/sizeof(OpenMM::Vec3));
            std::memcpy((void*) v.data(), buffer, v.size()*sizeof(OpenMM::Vec3));
            self->setVelocityField(context, v);
        }
        %pythoncode %{
            @staticmethod
            def cast(force):
                """The LBFluidForce behind a Force (e.g. from System.getForce). It is a view of the same
                object and keeps the given wrapper alive."""
                view = LBFluidForce._cast(force)
                view._cast_from = force
                return view

            def __copy__(self):
                return _typed_clone(self, LBFluidForce)

            def __deepcopy__(self, memo):
                return self.__copy__()

            def getVelocityField(self, context):
                """Fluid velocity at every node, nm/ps, as a numpy array of shape (nx, ny, nz, 3)."""
                import numpy
                nx, ny, nz = self.getGridSize()
                return numpy.frombuffer(self._velocityFieldBytes(context), dtype=numpy.float64).reshape(nx, ny, nz, 3).copy()

            def getWallForces(self, context):
                """The force the fluid exerted on each wall in the last step, kJ/mol/nm, from the momentum
                exchanged through the wall's links, as a numpy array of shape (3, 2, 3): [axis, side, component],
                side 0 the wall at the low end of the axis, 1 the one at the high end; zeros on periodic axes,
                and before the first step and after setVelocityField or setPositions until the next step.
                The normal component is the part beyond the fluid's reference pressure (rho c_s^2, the
                pressure of the fluid at rest). A link through an edge or a corner of the box gives each
                wall it crosses an equal share."""
                import numpy
                return numpy.frombuffer(self._wallForceBytes(context), dtype=numpy.float64).reshape(3, 2, 3).copy()

            def getParticleStresslets(self, context):
                """The stresslet of every sphere in the last step, kJ/mol, as a numpy array of shape
                (n_spheres, 3, 3): the symmetric, traceless first moment of the forces of its links about its
                centre (Batchelor 1970), S_ij = sum (r_i F_j + r_j F_i)/2 - (1/3) delta_ij r.F over the links.
                openmmlb.analysis.fibreStresslet and particleStress build on it."""
                import numpy
                return numpy.frombuffer(self._stressletBytes(context), dtype=numpy.float64).reshape(-1, 12)[:, :9].reshape(-1, 3, 3).copy()

            def getDensityField(self, context):
                """Fluid density at every node, amu/nm^3, as a numpy array of shape (nx, ny, nz)."""
                import numpy
                nx, ny, nz = self.getGridSize()
                return numpy.frombuffer(self._densityFieldBytes(context), dtype=numpy.float64).reshape(nx, ny, nz).copy()

            def getSolidField(self, context):
                """For every node, the index of the sphere it lies in, or -1 for fluid: numpy int32 (nx, ny, nz)."""
                import numpy
                nx, ny, nz = self.getGridSize()
                return numpy.frombuffer(self._solidFieldBytes(context), dtype=numpy.int32).reshape(nx, ny, nz).copy()

            def setVelocityField(self, context, velocities):
                """Set every node to equilibrium at the fluid's density and these velocities (nm/ps;
                array-like of shape (nx, ny, nz, 3), or an openmm.unit Quantity)."""
                import numpy
                from openmm import unit
                if unit.is_quantity(velocities):
                    velocities = velocities.value_in_unit(unit.nanometer/unit.picosecond)
                nx, ny, nz = self.getGridSize()
                u = numpy.asarray(velocities, dtype=numpy.float64)
                if u.shape != (nx, ny, nz, 3):
                    raise ValueError("LBFluidForce.setVelocityField: velocities have shape %s; the grid needs (%d, %d, %d, 3)" % (u.shape, nx, ny, nz))
                self._setVelocityFieldBytes(context, numpy.ascontiguousarray(u).tobytes())
        %}
    }
};

class FibreForces {
public:
    static std::string bendingEnergy(bool withRestAngle);
    static std::string repulsionEnergy();
    static std::string wallEnergy(int axis, double length);
    static double repulsionRange();
};

class FibreIntegrator : public OpenMM::Integrator {
public:
    explicit FibreIntegrator(double stepSize);
    /* step() runs in chunks of about 0.1 s with the GIL released; between chunks Python handles its
       signals, so Ctrl-C ends it with KeyboardInterrupt after a whole LB step, the Context usable. */
    %exception step {
        try {
            $action
        } catch (OpenMMLB::PythonErrorSet&) {
            return NULL;
        } catch (std::exception& e) {
            PyObject* mm = PyImport_AddModule("openmm");
            PyObject* openmm_exception = PyObject_GetAttrString(mm, "OpenMMException");
            PyErr_SetString(openmm_exception, const_cast<char*>(e.what()));
            Py_DECREF(openmm_exception);
            return NULL;
        }
    }
    %extend {
        void step(int steps) {
            if (steps < 0) {
                self->step(steps); // its own error
                return;
            }
            int done = 0, chunk = 1;
            while (done < steps) {
                const int n = std::min(chunk, steps - done);
                std::string error;
                const auto start = std::chrono::steady_clock::now();
                Py_BEGIN_ALLOW_THREADS
                try {
                    self->step(n);
                } catch (std::exception& e) {
                    error = e.what();
                    if (error.empty())
                        error = "unknown error";
                }
                Py_END_ALLOW_THREADS
                if (!error.empty())
                    throw OpenMM::OpenMMException(error);
                done += n;
                if (PyErr_CheckSignals() != 0)
                    throw OpenMMLB::PythonErrorSet();
                const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                if (seconds < 0.05 && chunk < (1 << 20))
                    chunk *= 2;
            }
        }
    }
    %extend {
        /* beginQuery waits with the GIL released: the stepping thread needs it at the end of its chunk. */
        void beginQuery() const {
            Py_BEGIN_ALLOW_THREADS
            self->beginQuery();
            Py_END_ALLOW_THREADS
        }
    }
    void endQuery() const;
    int addFibre(const std::vector<int>& particles, const std::vector<double>& radii = std::vector<double>());
    int getNumFibres() const;
    void setFibreRigid(int fibre, bool rigid);
    bool getFibreRigid(int fibre) const;
    void setFibreTorsionalStiffness(int fibre, double stiffness);
    double getFibreTorsionalStiffness(int fibre) const;
    void setFibreSubsteps(int fibre, int substeps);
    int getFibreSubsteps(int fibre) const;
    int getSubsteps() const;
    double getFibreModeFrequency(int fibre) const;
    void setSubstepForceGroups(int groups);
    int getSubstepForceGroups() const;
    void setRecoveryInterval(int steps);
    int getRecoveryInterval() const;
    void getAngularVelocities(std::vector<Vec3>& angularVelocities) const;
    void setAngularVelocities(const std::vector<Vec3>& angularVelocities);
    %extend {
        PyObject* getFibreParticles(int fibre) const {
            const std::vector<int>& particles = self->getFibreParticles(fibre);
            PyObject* list = PyList_New(particles.size());
            for (size_t i = 0; i < particles.size(); i++)
                PyList_SET_ITEM(list, i, PyLong_FromLong(particles[i]));
            return list;
        }
        PyObject* getFibreRadii(int fibre) const {
            const std::vector<double>& radii = self->getFibreRadii(fibre);
            PyObject* list = PyList_New(radii.size());
            for (size_t i = 0; i < radii.size(); i++)
                PyList_SET_ITEM(list, i, PyFloat_FromDouble(radii[i]));
            return list;
        }
        PyObject* getFibreTwists(int fibre) const {
            std::vector<double> twists;
            self->getFibreTwists(fibre, twists);
            PyObject* list = PyList_New(twists.size());
            for (size_t i = 0; i < twists.size(); i++)
                PyList_SET_ITEM(list, i, PyFloat_FromDouble(twists[i]));
            return list;
        }
        static OpenMMLB::FibreIntegrator& _cast(OpenMM::Integrator& integrator) {
            OpenMMLB::FibreIntegrator* i = dynamic_cast<OpenMMLB::FibreIntegrator*>(&integrator);
            if (i == NULL)
                throw OpenMM::OpenMMException("FibreIntegrator.cast: the Integrator is not a FibreIntegrator");
            return *i;
        }
        static bool isinstance(OpenMM::Integrator& integrator) {
            return (dynamic_cast<OpenMMLB::FibreIntegrator*>(&integrator) != NULL);
        }
        %pythoncode %{
            @staticmethod
            def cast(integrator):
                """The FibreIntegrator behind an Integrator (e.g. from XmlSerializer). It is a view of
                the same object and keeps the given wrapper alive."""
                view = FibreIntegrator._cast(integrator)
                view._cast_from = integrator
                return view

            def __copy__(self):
                return _typed_clone(self, FibreIntegrator)

            def __deepcopy__(self, memo):
                return self.__copy__()
        %}
    }
};

}
