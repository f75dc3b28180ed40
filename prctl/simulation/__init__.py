"""prctl.simulation: time integration.

* ``integrators``: the integrators (fixed-step RK4 as in the paper, CVODES) and their building blocks;
* ``simulator``: simulation of any model family in regular waves (``simulate``, ``simulate_batch``).
"""
