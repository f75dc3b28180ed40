"""prctl.model: the ship models and their data.

* ``tables``: the paper's tables, loaded from ``data/`` into frozen dataclasses;
* ``ships``: ships as data (a folder with a ``ship.toml``); ``ship_toml_docs``: what each key means;
* ``coefficients``: the 3rd-order model's coefficients away from the tabulated conditions (``CoefficientModel``);
* ``conditions``: the one resolver from options to a ``Condition``; ``factors``: correction factors;
* ``family``: the model-family interface (``ModelFamily``) and its registry;
* ``third_order``: the paper's 3-DOF 3rd-order model (``ShipModel``, ``Condition``; the benchmark);
* ``hull_model``, ``wetted``, ``radiation``: the hull model (forces from the instantaneous wetted hull,
  radiation by Cummins' equation);
* ``linearisation``: the calm-water state-space model (python-control).
"""
