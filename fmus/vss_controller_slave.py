"""VSSController FMU: the thesis's variable-structure controller with an optional boundary layer
(models.controller)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class VSSController(ComponentSlave):
    model_class = models.VSSController
