"""prctl.analysis: validation, Floquet analysis and stability charts, exceedance in irregular seas, the
early-warning monitor, continuation of the roll orbits and bifurcation diagrams."""
