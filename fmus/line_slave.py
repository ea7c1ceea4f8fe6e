"""Line FMU: a hydraulic line by the method of characteristics (models.line)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class Line(ComponentSlave):
    model_class = models.Line
