"""prctl.plant: the ship as a controlled plant.

* ``actuators``: the actuators (U-tank, ideal tank, speed, heading) behind one ``Actuator`` protocol, registered
  by name;
* ``actuated_ship``: the ship with an actuator as one CasADi expression ẋ = f(x, u, p);
* ``sensors``: what a controller sees of the ship;
* ``fmu``: the ship as a Functional Mock-up Unit.
"""
