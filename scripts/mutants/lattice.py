"""Mutants of the fluid: the moving-wall term, Guo's forcing, the equilibrium."""

GUO_REFERENCE = ("core/src/LBFluidT.cpp", "forcing = 1.0 - 0.5/params.tau;",
                 "forcing = 1.1*(1.0 - 0.5/params.tau);")
GUO_CPU = ("platforms/cpu/sweep/CpuSweep.cpp", "const double forcing = 1.0 - 0.5/call.tau;",
           "const double forcing = 1.1*(1.0 - 0.5/call.tau);")
QUADRATIC_REFERENCE = ("core/include/openmmlb/D3Q15.h",
                       "return w[q]*(drho + rho*(3.0*cu + 4.5*cu*cu - 1.5*uu));",
                       "return w[q]*(drho + rho*(3.0*cu + 1.02*(4.5*cu*cu - 1.5*uu)));")
QUADRATIC_CPU = [("platforms/cpu/sweep/CpuSweep.cpp",  # the moving populations, then the rest population
                  "square = (Real(4.5)*cu)*cu, uu15 = Real(1.5)*uu;",
                  "square = Real(1.02)*((Real(4.5)*cu)*cu), uu15 = Real(1.02)*(Real(1.5)*uu);"),
                 ("platforms/cpu/sweep/CpuSweep.cpp",
                  "eq0 = w0*(drho - rho*(Real(1.5)*uu));",
                  "eq0 = w0*(drho - rho*(Real(1.02)*(Real(1.5)*uu)));")]

CHANNEL = "test_fluid_flows.py::test_channel_is_parabola_plus_tau_dependent_slip"
ADVECTS = "test_fluid_flows.py::test_quadratic_equilibrium_advects"

MUTANTS = {
    "wall moving-wall term x0.9": {
        "why": "eq. 13 at walls: the moving-wall term 6 w c.U scaled by 0.9",
        "edits": [("core/src/LBFluid.cpp", "link.shift = lattice::movingWallShift(q, lattice::cdot(q, U));",
                   "link.shift = 0.9*lattice::movingWallShift(q, lattice::cdot(q, U));")],
        "first": ["test_fluid_3d.py::test_duct_with_all_walls_sliding_moves_as_one"]},
    "sphere moving-wall term x0.9": {
        "why": "eq. 13 at spheres: the moving-wall term scaled by 0.9",
        "edits": [("core/include/openmmlb/D3Q15.h", "return gPost - movingWallShift(q, cU);",
                   "return gPost - 0.9*movingWallShift(q, cU);")],
        "first": ["test_coupling_scales.py::test_free_sphere_in_shear_is_the_same_in_physical_units"]},
    "Guo prefactor x1.1 (Reference)": {
        "why": "Guo's prefactor 1 - 1/(2 tau) scaled by 1.1 on the Reference platform",
        "edits": [GUO_REFERENCE], "first": [CHANNEL]},
    "Guo prefactor x1.1 (CPU)": {
        "why": "Guo's prefactor scaled by 1.1 in the CPU sweep",
        "edits": [GUO_CPU], "first": [CHANNEL]},
    "quadratic term x1.02 (Reference)": {
        "why": "the quadratic part of the equilibrium (eq. 8) scaled by 1.02 on the Reference platform",
        "edits": [QUADRATIC_REFERENCE], "first": [ADVECTS]},
    "quadratic term x1.02 (CPU)": {
        "why": "the quadratic part of the equilibrium scaled by 1.02 in the CPU sweep",
        "edits": QUADRATIC_CPU, "first": [ADVECTS]},
}
