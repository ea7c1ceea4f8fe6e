"""PressureSource FMU: an ideal pressure boundary (models.sources)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class PressureSource(ComponentSlave):
    model_class = models.PressureSource
