"""prctl.stability: Floquet theory of the upright ship and the maps built on it.

* ``floquet``: Floquet multipliers of periodic orbits (generic, Hill's equation);
* ``ship_floquet``: the 3rd-order model's upright orbit; ``hull_floquet``: the hull model's (with its radiation
  memory) and the quasi-static verdict of long encounter periods;
* ``growth_grid``: the Floquet multiplier on a grid of speed, wave frequency and amplitude;
* ``bistability``: where a large roll orbit coexists with the stable upright ship.
"""
