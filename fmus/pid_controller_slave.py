"""PIDController FMU: the thesis's discrete PID, incremental or positional (models.controller)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class PIDController(ComponentSlave):
    model_class = models.PIDController
