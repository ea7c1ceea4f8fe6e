"""Volume FMU: a lumped oil volume as a one-step TLM element (models.volume)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class Volume(ComponentSlave):
    model_class = models.Volume
