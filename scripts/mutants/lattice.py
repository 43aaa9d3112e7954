"""Mutants of the fluid: the moving-wall term, Guo's forcing, the equilibrium."""

GUO = ("core/include/openmmlb/D3Q15.h", "const double forcing = 1.0 - 0.5/tau;",
       "const double forcing = 1.1*(1.0 - 0.5/tau);")
QUADRATIC = [("core/include/openmmlb/D3Q15.h",
              "s.isotropic = R(-1.5)*mulAdd(",
              "s.isotropic = R(-1.5*1.02)*mulAdd("),
             ("core/include/openmmlb/D3Q15.h",
              "even = mulAdd(s.wr[c], mulAdd(R(4.5)*cu, cu, s.isotropic), even);",
              "even = mulAdd(s.wr[c], mulAdd(R(4.5*1.02)*cu, cu, s.isotropic), even);")]

CHANNEL = "test_fluid_flows.py::test_channel_is_parabola_plus_tau_dependent_slip"
ADVECTS = "test_fluid_flows.py::test_quadratic_equilibrium_advects"

MUTANTS = {
    "wall moving-wall term x0.9": {
        "why": "eq. 13 at walls: the moving-wall term 6 w c.U scaled by 0.9",
        "edits": [("core/src/BoundaryLinks.cpp", "link.shift = lattice::movingWallShift(q, lattice::cdot(q, U));",
                   "link.shift = 0.9*lattice::movingWallShift(q, lattice::cdot(q, U));")],
        "first": ["test_fluid_3d.py::test_duct_with_all_walls_sliding_moves_as_one"]},
    "sphere moving-wall term x0.9": {
        "why": "eq. 13 at spheres: the moving-wall term scaled by 0.9",
        "edits": [("core/include/openmmlb/D3Q15.h", "return gPost - movingWallShift(q, cU);",
                   "return gPost - 0.9*movingWallShift(q, cU);")],
        "first": ["test_coupling_scales.py::test_free_sphere_in_shear_is_the_same_in_physical_units"]},
    "Guo prefactor x1.1": {
        "why": "Guo's prefactor 1 - 1/(2 tau) scaled by 1.1 (D3Q15::Collision, both platforms)",
        "edits": [GUO], "first": [CHANNEL]},
    "quadratic term x1.02": {
        "why": "the quadratic part of the equilibrium (eq. 8) scaled by 1.02 in the collision (D3Q15::prepare and relaxPair, both platforms)",
        "edits": QUADRATIC, "first": [ADVECTS]},
}
