"""Mutants of the sphere coupling: the unit conversions of the wrench and the implicit drag, the
covering impulse's torque (eq. 15), the link torques (eqs. 16-17)."""

KERNELS = "core/src/FluidKernel.cpp"
SOLID = "core/src/LBFluidSpheres.cpp"
FLUID = "core/src/LBFluidT.cpp"
DRAG = "const double dragScale[2][2] = {{uf*dt/dx, uf*dt}, {uf*dt, uf*dx*dt}};"
TESTS = "test_coupling_scales.py::"

MUTANTS = {
    "drag conversion: translation without 1/dx": {
        "why": "the implicit drag's translational block converted with uf dt instead of uf dt/dx (xi = U dt/dx)",
        "edits": [(KERNELS, DRAG, "const double dragScale[2][2] = {{uf*dt, uf*dt}, {uf*dt, uf*dx*dt}};")],
        "first": [TESTS + "test_released_sphere_is_the_same_in_physical_units",
                  TESTS + "test_free_sphere_in_shear_is_the_same_in_physical_units"]},
    "drag conversion: rotation without dx": {
        "why": "the implicit drag's rotational block converted with uf dt instead of uf dx dt",
        "edits": [(KERNELS, DRAG, "const double dragScale[2][2] = {{uf*dt/dx, uf*dt}, {uf*dt, uf*dt}};")],
        "first": [TESTS + "test_free_sphere_in_shear_is_the_same_in_physical_units",
                  TESTS + "test_released_sphere_is_the_same_in_physical_units"]},
    "wrench conversion: torque without dx": {
        "why": "the lattice torque converted with uf instead of uf dx (force x length)",
        "edits": [(KERNELS, "const double wrenchScale[2] = {uf, uf*dx};", "const double wrenchScale[2] = {uf, uf};")],
        "first": [TESTS + "test_free_sphere_in_shear_is_the_same_in_physical_units",
                  TESTS + "test_spinning_sphere_decays_at_the_stokes_rotlet_rate"]},
    "covered node torque sign": {
        "why": "eq. 15: the torque (x - R) x j of a node the sphere covers given with the wrong sign",
        "edits": [(SOLID, "impulse.w[3+d] += torque[d];", "impulse.w[3+d] -= torque[d];")],
        "first": [TESTS + "test_angular_momentum_of_fluid_and_a_moving_spinning_sphere_is_conserved"]},
    "uncovered node torque sign": {
        "why": "eq. 15: the torque (x - R) x rho_new U_b paid for a node the sphere uncovers given with the wrong sign",
        "edits": [(SOLID, "impulse.w[3+d] -= torque[d];", "impulse.w[3+d] += torque[d];")],
        "first": [TESTS + "test_angular_momentum_of_fluid_and_a_moving_spinning_sphere_is_conserved"]},
    "link torque x0.9": {
        "why": "eqs. 16-17: the torque r x dP of the links' explicit momentum exchange scaled by 0.9",
        "edits": [(FLUID, "coupling.wrench[3+d] = pending[s].w[3+d] + (T[d] - torque[d]);",
                   "coupling.wrench[3+d] = pending[s].w[3+d] + 0.9*(T[d] - torque[d]);")],
        "first": [TESTS + "test_spinning_sphere_decays_at_the_stokes_rotlet_rate"]},
}
