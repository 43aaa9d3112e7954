"""Mutants of the method, one module per area; each module defines MUTANTS (see check_mutants.py)."""
