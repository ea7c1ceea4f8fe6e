"""SignalSource FMU: constant, step, ramp, sine and trapezoid signals (models.signal)."""

import models
from fmus._component import ComponentSlave, keep_module_alive

keep_module_alive(globals())


class SignalSource(ComponentSlave):
    model_class = models.SignalSource
