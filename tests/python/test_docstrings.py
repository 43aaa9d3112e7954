"""help() shows readable docstrings: no raw doxygen @param/@return from the C++ doc comments."""

import re

import openmmlb
from test_naming import CLASSES, MODULES


def test_no_docstring_shows_raw_doxygen_tags():
    # the SWIG classes' docstrings come from the C++ doc comments (python/make_docstrings.py)
    raw = []
    for owner in MODULES + CLASSES + [openmmlb.LBFluidForce, openmmlb.FibreIntegrator, openmmlb.FibreForces]:
        for name in [None] + dir(owner):
            value = owner if name is None else getattr(owner, name, None)
            doc = getattr(value, "__doc__", None) or ""
            if re.search(r"@(param|return|throws)\b", doc):
                raw.append("%s.%s" % (getattr(owner, "__name__", owner), name))
    assert raw == []
    text = openmmlb.LBFluidForce.getWallVelocities.__doc__
    assert "Returns" in text and "lowVelocity" in text and "highVelocity" in text
