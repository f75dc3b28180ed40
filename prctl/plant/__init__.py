"""prctl.plant: the ship as a controlled plant.

* ``actuators``: the actuators (U-tank, ideal tank, speed, heading) behind one ``Actuator`` protocol, registered
  by name;
* ``actuated_ship``: the ship with an actuator as one CasADi expression ẋ = f(x, u, p);
* ``hull_plant``: the hull model (large roll) with an actuator, the plant of a closed loop on the hull model;
* ``sensors``: what a controller sees of the ship;
* ``fmu``: the ship as a Functional Mock-up Unit;
* ``polar_map``: a polar map of parametric-roll risk as data and its operator guidance (the nearest safe speed and
  heading), used by the polar study and the supervisor.
"""
