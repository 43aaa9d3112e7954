"""Build fibres (chains of touching spheres) and free spheres in one call each.

A :class:`FibreBuilder` owns the forces a suspension needs and adds only those the scene uses:

- bending (Qi 2007, eqs. 2-5): a ``CustomCompoundBondForce`` over three consecutive spheres with
  energy (EI/2D) (theta - theta0)^2, theta the angle between the two bonds at the middle sphere,
  EI = E pi a^4/4; joints with a rest angle theta0 != 0 go into a second force, made only when
  some joint has one;
- torsion (eq. 6): only when a shear modulus is given, as k_t = G pi a^3/4 in the integrator;
- short-range repulsion (eq. 18), F = K exp[-H (r - D)/D] for r >= D and K for r < D between spheres
  that are not bonded neighbours: only when some pair can come close (a flexible fibre of 3 or more
  spheres, or more than one body), and against walls only when the fluid has walls. One fibre alone
  (up to 32 spheres) gets it as a ``CustomBondForce`` over its non-neighbouring pairs, which the
  integrator evaluates without OpenMM's force pass; from two bodies on it is a
  ``CustomNonbondedForce`` with a cutoff of 2.4 diameters;
- the radial and tangential constraints, by ``FibreIntegrator.addFibre``.

The builder also keeps an OpenMM ``Topology`` (a chain per fibre, a residue and an atom per sphere,
bonds along the chain) so that PDB and DCD output opens in mdtraj.
"""

import math

import numpy as np
import openmm as mm
from openmm import app, unit

from . import units as _units
from .core import FibreForces, FibreIntegrator
from . import _deprecated

# The energies of the bending, repulsion and wall forces (C++ FibreForces, one definition for both languages).
BENDING_ENERGY = FibreForces.bendingEnergy(False)
BENDING_ENERGY_REST = FibreForces.bendingEnergy(True)

# The largest rest angle at which the neighbours of a joint do not overlap: |R_i+1 - R_i-1| = 2 D cos(theta0/2) >= D.
MAX_REST_ANGLE = 2 * math.pi / 3

REPULSION_ENERGY = FibreForces.repulsionEnergy()
REPULSION_RANGE = FibreForces.repulsionRange()


class Fibre:
    """What :meth:`FibreBuilder.addFibre` made: the particle indices, the integrator's fibre index,
    the sphere radius, the bending constant kb = EI/D (kJ/mol), the torsional stiffness (kJ/mol/rad)
    and the rest angle of each interior joint (rad)."""

    def __init__(self, particles, index, radius, bending_constant, torsional_stiffness, rigid, rest_angles):
        self.rest_angles = rest_angles
        self.particles = particles
        self.index = index
        self.radius = radius
        self.bending_constant = bending_constant
        self.torsional_stiffness = torsional_stiffness
        self.rigid = rigid

    def __repr__(self):
        return "Fibre(%d spheres, particles %d..%d, %s)" % (
            len(self.particles), self.particles[0], self.particles[-1], "rigid" if self.rigid else "flexible")


class FibreBuilder:
    """Adds fibres and spheres to a System, its LBFluidForce and its FibreIntegrator.

    Parameters
    ----------
    system : openmm.System
    integrator : openmmlb.FibreIntegrator
    fluid : openmmlb.LBFluidForce or None
        spheres are added to it; its spacing, step and density set the lattice unit of the
        repulsion strength K.
    repulsion_strength : float or None
        K of eq. 18 in kJ/mol/nm; default: 1 lattice force unit, rho dx^4/dt^2, as in the paper.
    repulsion_range : float
        H of eq. 18 (dimensionless; the paper's 10).
    bending_force_group : int
        the force group of the bending forces (0-31; default 1). The integrator evaluates it at every
        fibre substep (``setSubstepForceGroups``) and the other groups (repulsion, your own forces)
        once per LB step; stiff fibres take several substeps per LB step (see
        ``FibreIntegrator.setFibreSubsteps``). Put any other stiff internal force in this group too.
    """

    def __init__(self, system, integrator, fluid=None, repulsion_strength=None, repulsion_range=10.0,
                 bending_force_group=1):
        if not FibreIntegrator.isinstance(integrator):
            raise TypeError("FibreBuilder: integrator must be an openmmlb.FibreIntegrator")
        self.system = system
        self.integrator = integrator
        self.fluid = fluid
        repulsion_strength = _units.strip(repulsion_strength, _units.FORCE, "FibreBuilder: repulsion_strength")
        if repulsion_strength is None:
            if fluid is None:
                raise ValueError("FibreBuilder: without a fluid, give repulsion_strength (K of eq. 18, kJ/mol/nm)")
            dx = fluid.getSpacing()
            dt = integrator.getStepSize().value_in_unit(unit.picosecond)
            repulsion_strength = fluid.getDensity() * dx ** 4 / dt ** 2
        if not repulsion_strength > 0 or not repulsion_range > 0:
            raise ValueError("FibreBuilder: repulsion_strength = %r and repulsion_range = %r must be positive"
                             % (repulsion_strength, repulsion_range))
        if bending_force_group != int(bending_force_group) or not 0 <= bending_force_group <= 31:
            raise ValueError("FibreBuilder: bending_force_group = %r is not allowed: use an integer 0 to 31"
                             % (bending_force_group,))
        self.bending_force_group = int(bending_force_group)
        self.repulsion_strength = float(repulsion_strength)
        self.repulsion_range = float(repulsion_range)
        self.topology = app.Topology()
        box = [v.value_in_unit(unit.nanometer) for v in system.getDefaultPeriodicBoxVectors()]
        self.topology.setPeriodicBoxVectors(box * unit.nanometer)
        self.positions = []  # nm, one per particle the builder added (and placeholders for others)
        self.fibres = []
        self.bodies = 0  # fibres and free spheres: more than one means pairs can meet
        self._radius = {}
        self._atoms = {}
        self._bending = {False: None, True: None}  # straight and curved joints
        self._repulsion = None
        self._walls = []

    # ---- public ---------------------------------------------------------------------------

    def addFibre(self, n_spheres, diameter, start, direction, density, young_modulus,
                  shear_modulus=None, rigid=False, rest_angle=0.0, bend_toward=None):
        """Add a fibre of touching spheres in its rest shape; returns a :class:`Fibre`.

        Every argument with a unit takes a plain number in the unit given or an ``openmm.unit``
        Quantity of a compatible unit (1 g/cm^3 becomes 602.2 amu/nm^3, 1 GPa 602.2 kJ/mol/nm^3).

        Parameters
        ----------
        n_spheres : int (at least 2)
        diameter : float, nm (the bond length D)
        start : Vec3 or sequence, nm: the centre of the first sphere
        direction : Vec3 or sequence: the fibre axis (normalised here)
        density : float, amu/nm^3: sphere mass = density * pi D^3/6
        young_modulus : float, kJ/mol/nm^3 (paper's E): bending constant EI/D with EI = E pi a^4/4
        shear_modulus : float or None, kJ/mol/nm^3: torsional stiffness k_t = G pi a^3/4; None: no torsion
        rigid : bool: move as one rigid body (no bending or torsion terms are added)
        rest_angle : float or sequence of n_spheres - 2 floats, rad, each in [0, 2 pi/3]: theta0 of eq. 2
            at each interior joint (one value: the same at every joint, a circular arc); 0: straight
        bend_toward : Vec3 or sequence, needed when a rest angle is not 0: the fibre is built in the
            plane of direction and bend_toward, each joint turning the next bond toward bend_toward
        """
        if n_spheres != int(n_spheres) or n_spheres < 2:
            raise ValueError("addFibre: n_spheres = %r is not allowed: a fibre needs a whole number of spheres, "
                             "at least 2" % (n_spheres,))
        n_spheres = int(n_spheres)
        diameter = _units.strip(diameter, _units.NANOMETER, "addFibre: diameter")
        density = _units.strip(density, _units.DENSITY, "addFibre: density")
        young_modulus = _units.strip(young_modulus, _units.PRESSURE, "addFibre: young_modulus")
        shear_modulus = _units.strip(shear_modulus, _units.PRESSURE, "addFibre: shear_modulus")
        rest_angle = _units.strip(rest_angle, _units.ANGLE, "addFibre: rest_angle")
        for name, value in (("diameter", diameter), ("density", density), ("young_modulus", young_modulus)):
            if not value > 0:
                raise ValueError("addFibre: %s = %r must be positive" % (name, value))
        if shear_modulus is not None and not shear_modulus > 0:
            raise ValueError("addFibre: shear_modulus = %r must be positive (or None for no torsion)" % (shear_modulus,))
        axis = np.asarray(_nm(direction, "addFibre: direction"), dtype=float)
        if not np.linalg.norm(axis) > 0:
            raise ValueError("addFibre: direction = %r has no length" % (direction,))
        axis = axis / np.linalg.norm(axis)
        rest_angles = self._rest_angles(n_spheres, rest_angle)
        centres = _rest_shape(np.asarray(_nm(start, "addFibre: start"), dtype=float), axis, diameter, rest_angles, bend_toward)
        radius = 0.5 * diameter
        mass = density * math.pi * diameter ** 3 / 6
        chain = self.topology.addChain()
        particles = [self._add_sphere_particle(mass, radius, position, chain) for position in centres]
        for a, b in zip(particles[:-1], particles[1:]):
            self.topology.addBond(self._atom(a), self._atom(b))
        index = self.integrator.addFibre(particles, [] if self.fluid is not None else [radius] * n_spheres)
        bending = young_modulus * math.pi * radius ** 4 / 4 / diameter
        torsion = 0.0
        if rigid:
            self.integrator.setFibreRigid(index, True)
        else:
            for i in range(1, n_spheres - 1):
                theta0 = rest_angles[i - 1]
                self._bending_force(theta0 != 0).addBond(particles[i - 1:i + 2], [bending] + ([theta0] if theta0 else []))
            if shear_modulus is not None:
                torsion = shear_modulus * math.pi * radius ** 3 / 4
                self.integrator.setFibreTorsionalStiffness(index, torsion)
        fibre = Fibre(particles, index, radius, bending if not rigid else 0.0, torsion, rigid, rest_angles)
        self.fibres.append(fibre)
        self.bodies += 1
        self._update_repulsion(fibre)
        return fibre

    def addSphere(self, position, diameter, density, fixed=False):
        """Add a free sphere (or, with fixed=True, a fixed obstacle: a massless particle); returns its index.

        position: Vec3 or sequence (nm, or a Quantity); diameter: nm; density: amu/nm^3 (each a number or a
        Quantity of a compatible unit)."""
        diameter = _units.strip(diameter, _units.NANOMETER, "addSphere: diameter")
        density = _units.strip(density, _units.DENSITY, "addSphere: density")
        if not diameter > 0 or not density > 0:
            raise ValueError("addSphere: diameter = %r and density = %r must be positive" % (diameter, density))
        if self.fluid is None:
            raise ValueError("addSphere: a free sphere needs the builder's fluid")
        mass = 0.0 if fixed else density * math.pi * diameter ** 3 / 6
        chain = self.topology.addChain()
        particle = self._add_sphere_particle(mass, 0.5 * diameter, np.asarray(_nm(position, "addSphere: position"), dtype=float), chain)
        self.bodies += 1
        self._update_repulsion(None)
        return particle

    def addRandomFibres(self, count, n_spheres, diameter, density, young_modulus, seed, shear_modulus=None,
                        rigid=False, gap=None, region=None, direction=None, attempts=10000):
        """Add `count` straight fibres at random places, none overlapping another body or a wall; returns
        the list of :class:`Fibre`.

        The fibres go one at a time (random sequential addition): a centre uniform in the region, an
        axis uniform on the sphere (isotropic) unless `direction` is given, kept when every sphere is at
        least `gap` from every sphere already placed (the builder's, minimum image on periodic axes)
        and from the walls; a fibre that cannot be placed in `attempts` tries is an error that names the
        volume fraction asked for and the one reached.

        n_spheres, diameter, density, young_modulus, shear_modulus, rigid: as :meth:`addFibre`.
        seed : int: the random sequence (the same seed places the same fibres).
        gap : nm, the least surface-to-surface distance; default one lattice spacing of the fluid
            (so a fluid node lies between any two surfaces).
        region : ((x0, x1), (y0, y1), (z0, z1)) in nm or None (the whole box): the bodies lie wholly inside.
        direction : Vec3 or sequence or None: every fibre along it (None: isotropic).
        """
        diameter = _units.strip(diameter, _units.NANOMETER, "addRandomFibres: diameter")
        if n_spheres != int(n_spheres) or n_spheres < 2:
            raise ValueError("addRandomFibres: n_spheres = %r is not allowed: a fibre needs a whole number of "
                             "spheres, at least 2" % (n_spheres,))
        if not diameter > 0:
            raise ValueError("addRandomFibres: diameter = %r must be positive" % (diameter,))
        n_spheres = int(n_spheres)
        if direction is not None:
            direction = np.asarray(_nm(direction, "addRandomFibres: direction"), dtype=float)
            if not np.linalg.norm(direction) > 0:
                raise ValueError("addRandomFibres: direction = %r has no length" % (direction,))
            direction = direction / np.linalg.norm(direction)
        offsets = (np.arange(n_spheres) - 0.5 * (n_spheres - 1)) * diameter

        def shape(rng):
            axis = direction if direction is not None else _isotropic(rng)
            return offsets[:, None] * axis[None, :]

        placed = self._place_randomly("addRandomFibres", count, seed, gap, region, 0.5 * diameter, shape,
                                      n_spheres * math.pi * diameter ** 3 / 6, attempts)
        fibres = []
        for centres in placed:
            axis = centres[-1] - centres[0]
            fibres.append(self.addFibre(n_spheres, diameter, centres[0], axis, density, young_modulus,
                                        shear_modulus=shear_modulus, rigid=rigid))
        return fibres

    def addRandomSpheres(self, count, diameter, density, seed, gap=None, region=None, attempts=10000):
        """Add `count` free spheres at random places, none overlapping another body or a wall; returns their
        particle indices. seed, gap, region and attempts as :meth:`addRandomFibres`; diameter (nm) and
        density (amu/nm^3) as :meth:`addSphere`."""
        diameter = _units.strip(diameter, _units.NANOMETER, "addRandomSpheres: diameter")
        if not diameter > 0:
            raise ValueError("addRandomSpheres: diameter = %r must be positive" % (diameter,))
        placed = self._place_randomly("addRandomSpheres", count, seed, gap, region, 0.5 * diameter,
                                      lambda rng: np.zeros((1, 3)), math.pi * diameter ** 3 / 6, attempts)
        return [self.addSphere(centres[0], diameter, density) for centres in placed]

    def getPositions(self):
        """Positions of every particle of the System the builder knows, as a Quantity (nm)."""
        return [mm.Vec3(*p) for p in self.positions] * unit.nanometer

    # ---- internals ------------------------------------------------------------------------

    def _add_sphere_particle(self, mass, radius, position, chain):
        while len(self.positions) < self.system.getNumParticles():
            self.positions.append(np.zeros(3))  # particles added by someone else
        particle = self.system.addParticle(mass)
        self.positions.append(position)
        self._radius[particle] = radius
        if self.fluid is not None:
            self.fluid.addSphere(particle, radius)
        residue = self.topology.addResidue("SPH", chain)
        self._atoms[particle] = self.topology.addAtom("S", None, residue)
        for force in (self._repulsion, *self._walls):
            if force is not None and not isinstance(force, mm.CustomBondForce):
                self._add_repulsion_particle(force, particle)
        return particle

    def _place_randomly(self, where, count, seed, gap, region, radius, shape, body_volume, attempts):
        """Random sequential addition of `count` bodies of spheres of one radius: shape(rng) gives a body's
        sphere offsets from its centre; returns the bodies' sphere centres (nm), each body's array (n, 3)."""
        if count != int(count) or count < 0:
            raise ValueError("%s: count = %r is not allowed: give a whole number, 0 or more" % (where, count))
        if self.fluid is None:
            raise ValueError("%s: placing bodies needs the builder's fluid (its box and walls)" % where)
        dx = self.fluid.getSpacing()
        gap = dx if gap is None else _units.strip(gap, _units.NANOMETER, where + ": gap")
        if not gap >= 0:
            raise ValueError("%s: gap = %r must be 0 or more (nm)" % (where, gap))
        box = np.array(self.fluid.getGridSize(), dtype=float) * dx
        walls = np.array([self.fluid.hasWalls(axis) for axis in range(3)])
        lo, hi = np.zeros(3), box.copy()
        if region is not None:
            region = np.asarray([[_units.strip(v, _units.NANOMETER, where + ": region") for v in pair] for pair in region], dtype=float)
            if region.shape != (3, 2) or not np.all(region[:, 1] > region[:, 0]):
                raise ValueError("%s: region = %r is not allowed: give ((x0, x1), (y0, y1), (z0, z1)) in nm with "
                                 "x0 < x1, y0 < y1, z0 < z1" % (where, region.tolist()))
            lo, hi = region[:, 0], region[:, 1]
        # every sphere inside the region (radius from its faces; none on a periodic axis without a region)
        # and at least radius + gap from a wall
        inner_lo = lo + (radius if region is not None else np.where(walls, radius, 0.0))
        inner_hi = hi - (radius if region is not None else np.where(walls, radius, 0.0))
        inner_lo = np.where(walls, np.maximum(inner_lo, radius + gap), inner_lo)
        inner_hi = np.where(walls, np.minimum(inner_hi, box - radius - gap), inner_hi)
        volume = float(np.prod(hi - lo))
        existing = [(np.asarray(self.positions[p], dtype=float), r) for p, r in self._radius.items()]
        centres = np.array([c for c, _ in existing]).reshape(-1, 3)
        radii = np.array([r for _, r in existing], dtype=float)
        rng = np.random.default_rng(seed)
        bodies = []
        for placed in range(int(count)):
            for _ in range(int(attempts)):
                spheres = rng.uniform(lo, hi) + shape(rng)
                if np.any(spheres < inner_lo) or np.any(spheres > inner_hi):
                    continue
                if len(radii):
                    d = spheres[:, None, :] - centres[None, :, :]
                    d = np.where(walls, d, d - box * np.round(d / box))  # minimum image on periodic axes
                    if np.any(np.linalg.norm(d, axis=2) < radius + radii[None, :] + gap):
                        continue
                break
            else:
                raise ValueError(
                    "%s: could not place body %d of %d in %d attempts: the volume fraction asked for is %.4f, "
                    "reached %.4f (bodies of %.4g nm^3 in a region of %.4g nm^3, %.4g nm apart). Use fewer or "
                    "smaller bodies, a larger region or box, or a smaller gap"
                    % (where, placed + 1, count, attempts, count * body_volume / volume, placed * body_volume / volume,
                       body_volume, volume, gap))
            bodies.append(spheres)
            centres = np.vstack([centres, spheres])
            radii = np.concatenate([radii, np.full(len(spheres), radius)])
        return bodies

    def _atom(self, particle):
        return self._atoms[particle]

    def _bending_force(self, rest):
        """The bending force for straight (rest = False) or curved (True) joints, made on first use."""
        if self._bending[rest] is None:
            force = mm.CustomCompoundBondForce(3, BENDING_ENERGY_REST if rest else BENDING_ENERGY)
            force.addPerBondParameter("kb")
            if rest:
                force.addPerBondParameter("theta0")
            force.setName("FibreBendingRest" if rest else "FibreBending")
            force.setForceGroup(self.bending_force_group)
            mask = 1 << self.bending_force_group
            self.integrator.setSubstepForceGroups(mask - (1 << 32) if mask >= 1 << 31 else mask)  # a C int
            self.system.addForce(force)
            self._bending[rest] = force
        return self._bending[rest]

    @staticmethod
    def _rest_angles(n_spheres, rest_angle):
        if unit.is_quantity(rest_angle):
            rest_angle = rest_angle.value_in_unit(unit.radian)
        if np.ndim(rest_angle) == 0:
            angles = [float(rest_angle)] * (n_spheres - 2)
        else:
            angles = [float(a) for a in rest_angle]
            if len(angles) != n_spheres - 2:
                raise ValueError("addFibre: rest_angle has %d values; a fibre of %d spheres has %d interior joints"
                                 % (len(angles), n_spheres, n_spheres - 2))
        for angle in angles:
            if not 0 <= angle <= MAX_REST_ANGLE:
                raise ValueError("addFibre: rest_angle = %r rad is outside [0, 2 pi/3 = %.4f]: beyond it the "
                                 "neighbours of a joint overlap" % (angle, MAX_REST_ANGLE))
        return angles

    def _needs_repulsion(self, fibre):
        if self.bodies > 1:
            return True
        return fibre is not None and not fibre.rigid and len(fibre.particles) >= 3

    # A single flexible fibre of up to this many spheres gets its self-repulsion as a CustomBondForce
    # over its non-neighbouring pairs, which the integrator evaluates in place (without OpenMM's force
    # pass and its thread wake-ups); beyond it, and as soon as two bodies can meet, the pair search of
    # a CustomNonbondedForce.
    SELF_REPULSION_BONDS_UP_TO = 32

    def _repulsion_force(self, kind):
        """An empty eq. 18 force of this kind (CustomBondForce or CustomNonbondedForce) with K and H."""
        force = kind(REPULSION_ENERGY)
        force.setName("FibreRepulsion")
        force.addGlobalParameter("lb_repulsion_K", self.repulsion_strength)
        force.addGlobalParameter("lb_repulsion_H", self.repulsion_range)
        return force

    def _self_repulsion(self, fibre):
        """eq. 18 between the non-neighbouring spheres of one fibre, as bonds (same energy, no cutoff)."""
        force = self._repulsion_force(mm.CustomBondForce)
        for name in ("radius1", "radius2", "on1", "on2"):
            force.addPerBondParameter(name)
        particles = fibre.particles
        for i in range(len(particles)):
            for j in range(i + 2, len(particles)):
                a, b = particles[i], particles[j]
                force.addBond(a, b, [self._radius[a], self._radius[b], 1.0, 1.0])
        return force

    def _update_repulsion(self, fibre):
        if (self._repulsion is None and self.bodies == 1 and self._needs_repulsion(fibre)
                and len(fibre.particles) <= self.SELF_REPULSION_BONDS_UP_TO):
            self._repulsion = self._self_repulsion(fibre)
            self.system.addForce(self._repulsion)
        elif isinstance(self._repulsion, mm.CustomBondForce) and self.bodies > 1:
            # a second body: the pair search takes over, the bonds go
            for i in range(self.system.getNumForces()):
                if self.system.getForce(i).getName() == "FibreRepulsion":
                    self.system.removeForce(i)
                    break
            self._repulsion = None
        if self._repulsion is None and self._needs_repulsion(fibre):
            self._repulsion = self._repulsion_force(mm.CustomNonbondedForce)
            self._repulsion.addPerParticleParameter("radius")
            self._repulsion.addPerParticleParameter("on")
            for p in range(self.system.getNumParticles()):
                self._add_repulsion_particle(self._repulsion, p)
            for f in self.fibres:
                for a, b in zip(f.particles[:-1], f.particles[1:]):
                    self._repulsion.addExclusion(a, b)
            self._set_cutoff()
            self.system.addForce(self._repulsion)
        elif isinstance(self._repulsion, mm.CustomNonbondedForce):
            if fibre is not None:
                for a, b in zip(fibre.particles[:-1], fibre.particles[1:]):
                    self._repulsion.addExclusion(a, b)
            self._set_cutoff()
        if self.fluid is not None and not self._walls:
            for axis in range(3):
                if self.fluid.hasWalls(axis):
                    self._walls.append(self._wall_force(axis))

    def _set_cutoff(self):
        largest = 2 * max(self._radius.values())
        box = self.system.getDefaultPeriodicBoxVectors()
        half_box = 0.5 * min(box[i][i].value_in_unit(unit.nanometer) for i in range(3))
        cutoff = (1 + REPULSION_RANGE) * largest
        if cutoff < half_box:
            self._repulsion.setNonbondedMethod(mm.CustomNonbondedForce.CutoffPeriodic)
            self._repulsion.setCutoffDistance(cutoff)
        else:
            self._repulsion.setNonbondedMethod(mm.CustomNonbondedForce.NoCutoff)

    def _wall_force(self, axis):
        nx, ny, nz = self.fluid.getGridSize()
        length = (nx, ny, nz)[axis] * self.fluid.getSpacing()
        coordinate = "xyz"[axis]
        force = mm.CustomExternalForce(FibreForces.wallEnergy(axis, length))
        force.setName("FibreWallRepulsion" + coordinate.upper())
        force.addGlobalParameter("lb_repulsion_K", self.repulsion_strength)
        force.addGlobalParameter("lb_repulsion_H", self.repulsion_range)
        force.addPerParticleParameter("radius")
        force.addPerParticleParameter("on")
        for p in range(self.system.getNumParticles()):
            self._add_repulsion_particle(force, p)
        self.system.addForce(force)
        return force

    def _add_repulsion_particle(self, force, particle):
        radius = self._radius.get(particle, 0.0)
        on = 1.0 if particle in self._radius else 0.0
        if isinstance(force, mm.CustomNonbondedForce):
            while force.getNumParticles() < particle:
                force.addParticle([0.0, 0.0])
            force.addParticle([radius, on])
        elif on:
            force.addParticle(particle, [radius, on])


def _rest_shape(start, axis, diameter, rest_angles, bend_toward):
    """Sphere centres of a planar chain: the first bond along axis, each joint turning the next bond by
    its rest angle toward bend_toward, bonds exactly D long; checks that no two spheres overlap."""
    normal = None
    if any(rest_angles):
        if bend_toward is None:
            raise ValueError("addFibre: rest_angle is not 0, so give bend_toward (the direction the fibre curves toward)")
        toward = np.asarray(_nm(bend_toward, "addFibre: bend_toward"), dtype=float)
        toward = toward - toward.dot(axis) * axis
        if not np.linalg.norm(toward) > 1e-9 * max(1.0, np.linalg.norm(bend_toward)):
            raise ValueError("addFibre: bend_toward = %r is parallel to direction; it must point off the fibre axis"
                             % (bend_toward,))
        normal = toward / np.linalg.norm(toward)
    centres = [start]
    phi = 0.0
    for i in range(len(rest_angles) + 1):
        if i > 0:
            phi += rest_angles[i - 1]
        bond = axis if normal is None else math.cos(phi) * axis + math.sin(phi) * normal
        centres.append(centres[-1] + diameter * bond)
    centres = np.array(centres)
    for i in range(len(centres)):
        for j in range(i + 2, len(centres)):
            gap = np.linalg.norm(centres[j] - centres[i])
            if gap < diameter * (1 - 1e-9):
                raise ValueError("addFibre: with these rest angles spheres %d and %d overlap (centres %.4g nm apart, "
                                 "diameter %.4g nm); the rest angles turn the fibre back onto itself" % (i, j, gap, diameter))
    return centres


def _isotropic(rng):
    """A direction uniform on the unit sphere (a normalised Gaussian vector)."""
    while True:
        v = rng.standard_normal(3)
        norm = np.linalg.norm(v)
        if norm > 1e-12:
            return v / norm


def _nm(value, where):
    """Three coordinates in nm from a Vec3, a sequence (of numbers or Quantities) or a Quantity."""
    value = _units.strip(value, _units.NANOMETER, where)
    try:
        values = [float(v) for v in value]
    except TypeError:
        raise ValueError("%s = %r: give three coordinates (x, y, z)" % (where, value)) from None
    if len(values) != 3:
        raise ValueError("%s = %r has %d components; give three (x, y, z)" % (where, value, len(values)))
    return values


_deprecated.methods(FibreBuilder, ("add_fibre", "add_sphere", "get_positions"))
