"""Mutants of the fibre mechanics: torsion on a bent chain, held forces over substeps, the far wall,
the pair repulsion the integrator evaluates (its law and its cell list)."""

FILE = "test_fibre_mechanics.py::"  # relative to tests/python

MUTANTS = {
    "torsion twist about the first bond": {
        "why": "eq. 6: every joint's twist grows with the relative spin about the first bond, not its own",
        "edits": [("core/src/FibreStepKernel.cpp",
                   "fibre.twist[j] += h*(next[j+1].Omega - next[j].Omega).dot(midBonds[j]);",
                   "fibre.twist[j] += h*(next[j+1].Omega - next[j].Omega).dot(midBonds[0]);")],
        "first": [FILE + "test_torsion_on_a_bent_chain_conserves_energy_and_twists_about_each_bond"]},
    "held forces in the first substep only": {
        "why": "substeps: the forces held over the LB step (outside the substep groups) act in the first substep only",
        "edits": [("core/src/FibreStepKernel.cpp",
                   "                for (int i = 0; i < numParticles; i++)\n"
                   "                    forces[i] += heldForces[i];",
                   "                for (int i = 0; i < numParticles; i++)\n"
                   "                    forces[i] += 0.0*heldForces[i];")],
        "first": [FILE + "test_held_force_gives_momentum_f_t_with_substeps"]},
    "no repulsion from the high wall": {
        "why": "eq. 18 at walls: the term of the wall at x = nx dx dropped",
        "edits": [("openmmapi/src/FibreForces.cpp", "<< \"on*(e1 + e2);\"", "<< \"on*(e1 + 0*e2);\"")],
        "first": [FILE + "test_wall_repulsion_follows_eq_18_at_both_walls"]},
    "pair repulsion decays half as fast": {
        "why": "eq. 18 between spheres, as the integrator evaluates it: exp(-H g/(2D)) for exp(-H g/D)",
        "edits": [("core/src/PairRepulsion.cpp", "K*exp(-H*g/D)", "K*exp(-H*g/(2*D))")],
        "first": ["ctest:TestReferenceFibreIntegrator"]},
    "pair repulsion cell list without a neighbour": {
        "why": "the cell list's half shell without its (1, 1, 1) cell: pairs across a cell corner missed",
        "edits": [("core/src/PairRepulsion.cpp", "{1, 0, -1}, {1, 0, 0}, {1, 0, 1}, {1, 1, -1}, {1, 1, 0}, {1, 1, 1}};",
                   "{1, 0, -1}, {1, 0, 0}, {1, 0, 1}, {1, 1, -1}, {1, 1, 0}, {1, 1, 0}};")],
        "first": ["ctest:TestCpuFibreIntegrator"]},
}
