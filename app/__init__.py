"""prctl.app: the application layer (command line, reports, sweeps) above ``prctl.analysis`` and ``prctl.mpc``.

The core (``prctl``: tables, interp, model, simulate, integrators, linear, waves, cache) imports neither
analysis nor mpc nor this package; the contract is checked by import-linter (``lint-imports``) in CI.
"""
