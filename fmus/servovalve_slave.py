"""Servovalve FMU: the critical-centre four-way servovalve (models.valve)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class Servovalve(ComponentSlave):
    model_class = models.Servovalve
