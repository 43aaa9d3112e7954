"""Reporters in OpenMM's reporter protocol (usable in ``app.Simulation.reporters``) and files that
people's tools open: a CSV of every fibre's orientation and shape, VTK image data of the flow (.vti,
which ParaView reads), and PDB files whose B-factors are the sphere radii (VMD, NGL and PyMOL can
draw the spheres at their size).

    simulation = app.Simulation(builder.topology, system, integrator, platform)
    simulation.reporters.append(openmmlb.FibreReporter("fibres.csv", 100, builder))
    simulation.reporters.append(openmmlb.FlowFieldReporter("flow", 1000, fluid))
"""

import base64
import os
import struct

import numpy as np
from openmm import app, unit

from .core import FibreIntegrator, LBFluidForce
from . import _deprecated


class FibreReporter:
    """Writes one CSV row per fibre every reportInterval steps: the time (ps), the fibre's index,
    the angle of its end-to-end vector in the flow-gradient plane (degrees from the gradient axis x
    toward the flow y, unwrapped over the run), the end-to-end ratio |R_N - R_1|/((N - 1) D), the
    largest joint angle (degrees; 0 when straight), its curvature at that joint (1/nm, the joint
    angle over the bond length) and the total twist (rad, the sum of its bonds' twists).

    fibres: a FibreBuilder (its fibres) or a list of openmmlb.Fibre.
    append: continue an existing file after a restart from a checkpoint (keeps its rows and goes on
    unwrapping each fibre's angle from its last row) instead of starting it anew.
    """

    COLUMNS = ("time_ps", "fibre", "angle_deg", "end_to_end_ratio", "max_joint_angle_deg", "max_curvature_per_nm",
               "twist_rad")

    def __init__(self, file, reportInterval, fibres, append=False):
        self._interval = _interval("FibreReporter", reportInterval)
        self._fibres = list(fibres.fibres if hasattr(fibres, "fibres") else fibres)
        self._own = isinstance(file, str)
        self._angles = {}
        if append and not self._own:
            raise ValueError("FibreReporter: append=True needs a file name, not an open file")
        if append and os.path.exists(file) and os.path.getsize(file) > 0:
            with open(file) as f:
                header = f.readline().strip()
                if header != ",".join(self.COLUMNS):
                    raise ValueError("FibreReporter: cannot append to %s: its header %r is not a FibreReporter's" % (file, header))
                for line in f:  # the last unwrapped angle of each fibre
                    fields = line.split(",")
                    if len(fields) == len(self.COLUMNS):
                        self._angles[int(fields[1])] = np.radians(float(fields[2]))
            self._out = open(file, "a")
        else:
            self._out = open(file, "w") if self._own else file
            self._out.write(",".join(self.COLUMNS) + "\n")

    def describeNextReport(self, simulation):
        steps = self._interval - simulation.currentStep % self._interval
        return {"steps": steps, "periodic": False, "include": ["positions"]}

    def report(self, simulation, state):
        x = state.getPositions(asNumpy=True).value_in_unit(unit.nanometer)
        time = state.getTime().value_in_unit(unit.picosecond)
        integrator = simulation.integrator
        for fibre in self._fibres:
            p = x[fibre.particles]
            D = 2 * fibre.radius
            ends = p[-1] - p[0]
            angle = np.arctan2(ends[1], ends[0])
            if fibre.index in self._angles:  # unwrap against the last report
                angle += 2 * np.pi * np.round((self._angles[fibre.index] - angle) / (2 * np.pi))
            self._angles[fibre.index] = angle
            bonds = np.diff(p, axis=0)
            if len(bonds) > 1:
                cosines = np.einsum("ij,ij->i", bonds[:-1], bonds[1:]) / (
                    np.linalg.norm(bonds[:-1], axis=1) * np.linalg.norm(bonds[1:], axis=1))
                joint = float(np.arccos(np.clip(cosines, -1, 1)).max())
            else:
                joint = 0.0
            twist = 0.0
            if FibreIntegrator.isinstance(integrator) and not fibre.rigid:
                twist = float(np.sum(FibreIntegrator.cast(integrator).getFibreTwists(fibre.index)))
            ratio = np.linalg.norm(ends) / ((len(p) - 1) * D)
            self._out.write("%.6g,%d,%.6f,%.8f,%.6f,%.6g,%.6g\n" % (time, fibre.index, np.degrees(angle), ratio,
                                                                np.degrees(joint), joint / D, twist))
        self._out.flush()

    def __del__(self):
        if getattr(self, "_own", False):
            self._out.close()


def _interval(reporter, value):
    """The report interval as a positive int; a ValueError names any other value."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError("%s: reportInterval = %r is not allowed: it must be a whole number of steps, 1 or more" % (reporter, value))
    return int(value)


def writeVti(path, fluid, context, extra=None):
    """Write the fluid's velocity (nm/ps), density (amu/nm^3) and solid owner (the sphere index, -1
    for fluid) as VTK image data (XML, binary base64), one cell-centred point per node at
    ((i + 1/2) dx, ...). extra: more point arrays, {name: (nx, ny, nz) or (nx, ny, nz, 3) arrays}."""
    nx, ny, nz = fluid.getGridSize()
    dx = fluid.getSpacing()
    arrays = {"velocity": fluid.getVelocityField(context), "density": fluid.getDensityField(context),
              "solid": fluid.getSolidField(context).astype(np.int32)}
    arrays.update(extra or {})
    with open(path, "wb") as f:
        f.write(b'<?xml version="1.0"?>\n<VTKFile type="ImageData" version="1.0" byte_order="LittleEndian" '
                b'header_type="UInt64">\n')
        f.write(('  <ImageData WholeExtent="0 %d 0 %d 0 %d" Origin="%r %r %r" Spacing="%r %r %r">\n'
                 % (nx - 1, ny - 1, nz - 1, dx / 2, dx / 2, dx / 2, dx, dx, dx)).encode())
        f.write(('    <Piece Extent="0 %d 0 %d 0 %d">\n      <PointData Scalars="density" Vectors="velocity">\n'
                 % (nx - 1, ny - 1, nz - 1)).encode())
        for name, data in arrays.items():
            data = np.asarray(data)
            components = 3 if data.ndim == 4 else 1
            kind = {np.dtype(np.int32): "Int32", np.dtype(np.float64): "Float64"}.get(data.dtype)
            if kind is None:
                data, kind = data.astype(np.float64), "Float64"
            # VTK orders points with x fastest: (z, y, x) in numpy's C order
            ordered = np.ascontiguousarray(np.swapaxes(data, 0, 2) if components == 1 else np.transpose(data, (2, 1, 0, 3)))
            raw = ordered.astype(data.dtype.newbyteorder("<")).tobytes()
            f.write(('        <DataArray type="%s" Name="%s" NumberOfComponents="%d" format="binary">\n          '
                     % (kind, name, components)).encode())
            f.write(base64.b64encode(struct.pack("<Q", len(raw)) + raw))
            f.write(b"\n        </DataArray>\n")
        f.write(b"      </PointData>\n    </Piece>\n  </ImageData>\n</VTKFile>\n")


def readVti(path):
    """Read back a file written by writeVti: ({name: array shaped (nx, ny, nz[, 3])}, spacing)."""
    import xml.etree.ElementTree as ET
    root = ET.parse(path).getroot()
    image = root.find("ImageData")
    extent = [int(v) for v in image.get("WholeExtent").split()]
    shape = (extent[1] + 1, extent[3] + 1, extent[5] + 1)
    spacing = float(image.get("Spacing").split()[0])
    arrays = {}
    for array in image.iter("DataArray"):
        raw = base64.b64decode(array.text.strip())
        (length,) = struct.unpack("<Q", raw[:8])
        dtype = {"Float64": "<f8", "Int32": "<i4"}[array.get("type")]
        values = np.frombuffer(raw[8:8 + length], dtype=dtype)
        components = int(array.get("NumberOfComponents"))
        values = values.reshape(shape[2], shape[1], shape[0], components) if components > 1 else values.reshape(shape[::-1])
        arrays[array.get("Name")] = np.transpose(values, (2, 1, 0, 3)) if components > 1 else np.swapaxes(values, 0, 2)
    return arrays, spacing


class FlowFieldReporter:
    """Writes the flow every reportInterval steps as VTK image data, prefix_000123.vti (the step
    number), with the velocity, density and solid owner of every node, and a ParaView collection
    prefix.pvd that lists them with their times. append: after a restart from a checkpoint, keep the
    entries already in prefix.pvd (those of later steps than the restart are replaced as they are
    written again) instead of starting the collection anew."""

    def __init__(self, prefix, reportInterval, fluid, append=False):
        self._prefix = prefix
        self._interval = _interval("FlowFieldReporter", reportInterval)
        self._fluid = LBFluidForce.cast(fluid) if not isinstance(fluid, LBFluidForce) else fluid
        self._entries = []
        if append and os.path.exists(prefix + ".pvd"):
            import xml.etree.ElementTree as ET
            for dataset in ET.parse(prefix + ".pvd").getroot().iter("DataSet"):
                self._entries.append((float(dataset.get("timestep")), dataset.get("file")))
        directory = os.path.dirname(prefix)
        if directory:
            os.makedirs(directory, exist_ok=True)

    def describeNextReport(self, simulation):
        steps = self._interval - simulation.currentStep % self._interval
        return {"steps": steps, "periodic": False, "include": []}

    def report(self, simulation, state):
        path = "%s_%06d.vti" % (self._prefix, simulation.currentStep)
        writeVti(path, self._fluid, simulation.context)
        time = state.getTime().value_in_unit(unit.picosecond)
        # a restart writes steps again: their entries (and any later ones) give way to the new ones
        self._entries = [e for e in self._entries if e[0] < time] + [(time, os.path.basename(path))]
        with open(self._prefix + ".pvd", "w") as f:
            f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n')
            for time, name in self._entries:
                f.write('    <DataSet timestep="%r" file="%s"/>\n' % (time, name))
            f.write("  </Collection>\n</VTKFile>\n")


class SuspensionStressReporter:
    """Writes the stress of a sheared suspension every reportInterval steps as CSV rows: the time (ps),
    the wall shear stress tau_wall (kJ/mol/nm^3: the walls' force along their relative velocity over
    their area, from the momentum their links exchanged in the step), the particle shear stress (the
    gradient-flow component of (1/V) sum of the bodies' stresslets), the relative viscosity
    tau_wall/(mu lambda) with mu = rho nu and lambda = |U_high - U_low|/H, and the six components of the
    particle stress. The fluid is a Couette cell: walls on one axis.

    fluid: the LBFluidForce; bodies: lists of particles, one per body (default: a FibreBuilder's fibres
    and free spheres if `builder` is given, else every sphere its own body)."""

    COLUMNS = ("time_ps", "wall_shear_stress", "particle_shear_stress", "relative_viscosity",
               "particle_xx", "particle_yy", "particle_zz", "particle_xy", "particle_xz", "particle_yz")

    def __init__(self, file, reportInterval, fluid, builder=None, bodies=None):
        from . import analysis
        self._analysis = analysis
        self._interval = _interval("SuspensionStressReporter", reportInterval)
        self._fluid = LBFluidForce.cast(fluid) if not isinstance(fluid, LBFluidForce) else fluid
        try:
            self._gradient, self._flow, _, _ = analysis.couetteGeometry(self._fluid)
        except ValueError as error:
            raise ValueError("SuspensionStressReporter: %s" % error) from None
        if bodies is None and builder is not None:
            fibre_particles = {p for f in builder.fibres for p in f.particles}
            bodies = [list(f.particles) for f in builder.fibres]
            bodies += [[p] for p in builder._radius if p not in fibre_particles]
        self._bodies = bodies
        self._own = isinstance(file, str)
        self._out = open(file, "w") if self._own else file
        self._out.write(",".join(self.COLUMNS) + "\n")

    def describeNextReport(self, simulation):
        steps = self._interval - simulation.currentStep % self._interval
        return {"steps": steps, "periodic": False, "include": []}

    def report(self, simulation, state):
        context = simulation.context
        tau, rate, mu = self._analysis.wallShear(self._fluid, context)
        P = (self._analysis.particleStress(self._fluid, context, self._bodies) if self._fluid.getNumSpheres()
             else np.zeros((3, 3)))
        n = np.zeros(3)
        n[self._gradient] = 1.0
        shear = float(n @ P @ self._flow)
        time = state.getTime().value_in_unit(unit.picosecond)
        values = [time, tau, shear, tau / (mu * rate), P[0, 0], P[1, 1], P[2, 2], P[0, 1], P[0, 2], P[1, 2]]
        self._out.write(",".join("%.8g" % v for v in values) + "\n")
        self._out.flush()

    def __del__(self):
        if getattr(self, "_own", False):
            self._out.close()


def writePdb(path, builder, positions=None):
    """A PDB file of the builder's topology whose B-factor column holds each sphere's radius in
    angstrom (0 for particles that are not spheres), so that molecular viewers draw the spheres at
    their size (NGL: radiusType "bfactor"; VMD: radius from beta; PyMOL: alter all, vdw=b)."""
    positions = builder.getPositions() if positions is None else positions
    if unit.is_quantity(positions):
        positions = positions.value_in_unit(unit.nanometer)
    particle_of = {atom.index: particle for particle, atom in builder._atoms.items()}
    atoms = list(builder.topology.atoms())
    # the topology has an atom per particle the builder made; the positions are per particle
    coordinates = [positions[particle_of[atom.index]] for atom in atoms] * unit.nanometer
    with open(path, "w") as f:
        app.PDBFile.writeFile(builder.topology, coordinates, f)
    lines = []
    atom_iter = iter(atoms)
    with open(path) as f:
        for line in f:
            if line.startswith(("ATOM", "HETATM")):
                atom = next(atom_iter)
                radius = 10 * builder._radius.get(particle_of[atom.index], 0.0)
                line = line[:60] + "%6.2f" % radius + line[66:]
            lines.append(line)
    with open(path, "w") as f:
        f.write("REMARK   1 B-FACTORS ARE THE SPHERE RADII IN ANGSTROM (OPENMM-LB)\n")
        f.writelines(lines)


_deprecated.functions(globals(), ("write_vti", "read_vti", "write_pdb"))
