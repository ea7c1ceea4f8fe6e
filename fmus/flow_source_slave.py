"""FlowSource FMU: an ideal flow boundary, a blocked end at zero flow (models.sources)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class FlowSource(ComponentSlave):
    model_class = models.FlowSource
