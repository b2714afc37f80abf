"""LineGear design core: pure numpy (no FreeCAD).  Parameters, curves, frames, surfaces,
assembly placement and sliding rates of coplanar-axes line-gear pairs."""
from .params import (DEG, INPUTS, DesignError, PairParameters, Wheel, derived_quantities,
                     from_design)
from .design import load_design, read_design, write_design

__all__ = ["DEG", "INPUTS", "DesignError", "PairParameters", "Wheel", "derived_quantities",
           "from_design", "load_design", "read_design", "write_design"]
