"""Units at the API, the way OpenMM takes them: every argument with a dimension accepts a plain
number in OpenMM's units (nm, ps, amu, kJ/mol and what they make) or an ``openmm.unit`` Quantity of
any compatible unit, converted here. Per-particle SI quantities become OpenMM's molar ones (times
Avogadro's number): 1 g/cm^3 is 602.2 amu/nm^3, 1 GPa is 602.2 kJ/mol/nm^3. A Quantity of the wrong
dimension is a TypeError that names the unit expected.
"""

import openmm as mm
from openmm import unit

NANOMETER = unit.nanometer
PICOSECOND = unit.picosecond
DENSITY = unit.dalton / unit.nanometer ** 3
VISCOSITY = unit.nanometer ** 2 / unit.picosecond  # kinematic
VELOCITY = unit.nanometer / unit.picosecond
ACCELERATION = unit.nanometer / unit.picosecond ** 2
FORCE = unit.kilojoule_per_mole / unit.nanometer
PRESSURE = unit.kilojoule_per_mole / unit.nanometer ** 3  # Young's and shear moduli
TORSIONAL_STIFFNESS = unit.kilojoule_per_mole / unit.radian
ANGLE = unit.radian


def strip(value, expected, where):
    """``value`` as a number (or a sequence or Vec3 of numbers) in the unit ``expected``.

    value: a number or sequence of numbers, taken to be in ``expected`` already; a Quantity; or a
    sequence (or Vec3) of Quantities. where: "Class.method: name", for the error message.
    """
    if unit.is_quantity(value):
        return _convert(value, expected, where)
    if isinstance(value, (tuple, list)) and any(unit.is_quantity(v) for v in value):
        values = [_convert(v, expected, where) if unit.is_quantity(v) else v for v in value]
        return mm.Vec3(*values) if isinstance(value, mm.Vec3) else type(value)(values)
    return value


def _convert(quantity, expected, where):
    if expected is TORSIONAL_STIFFNESS and quantity.unit.is_compatible(unit.kilojoule_per_mole):
        return quantity.value_in_unit(unit.kilojoule_per_mole)  # per radian, the radian left implicit
    if not quantity.unit.is_compatible(expected):
        # OpenMM's masses and energies are molar (amu = g/mol, kJ/mol): a density in g/cm^3, a force
        # in newtons or a modulus in pascals is per particle; times Avogadro's number it is molar.
        molar = quantity * unit.AVOGADRO_CONSTANT_NA
        if molar.unit.is_compatible(expected):
            return molar.value_in_unit(expected)
        raise TypeError("%s = %s: the unit %s is not one of %s (use a Quantity compatible with %s, or a plain "
                        "number in %s)" % (where, quantity, quantity.unit, _dimension(expected), expected, expected))
    return quantity.value_in_unit(expected)


def _dimension(expected):
    names = {NANOMETER: "length", PICOSECOND: "time", DENSITY: "mass density", VISCOSITY: "kinematic viscosity (a dynamic viscosity divided by the density)",
             VELOCITY: "velocity", ACCELERATION: "acceleration", FORCE: "force", PRESSURE: "pressure (modulus)",
             TORSIONAL_STIFFNESS: "torsional stiffness", ANGLE: "angle"}
    return names.get(expected, "the expected dimension")


def viscosityFromTau(tau, spacing=1.0, step=1.0):
    """The kinematic viscosity (nm^2/ps) of the BGK relaxation time tau on a lattice of spacing dx
    (nm) stepped by dt (ps): nu = (tau - 1/2)/3 dx^2/dt; 1 and 1 give lattice units."""
    return (tau - 0.5) / 3.0 * spacing * spacing / step


def relaxationTime(viscosity, spacing=1.0, step=1.0):
    """The relaxation time tau of the kinematic viscosity nu (the inverse of :func:`viscosityFromTau`,
    as LBFluidForce.getRelaxationTime): tau = 1/2 + 3 nu dt/dx^2."""
    return 0.5 + 3.0 * viscosity * step / (spacing * spacing)
