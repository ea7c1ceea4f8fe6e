"""Cylinder FMU: the double-rod cylinder with friction, stops and leakage (models.cylinder)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class Cylinder(ComponentSlave):
    model_class = models.Cylinder
