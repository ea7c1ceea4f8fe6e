# The C declarations of models/sources.py (Cython's augmenting .pxd).

from models.cavitation cimport PortCavity
from models.interface cimport KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON, Model
from models.waves cimport port_flow, port_pressure

cdef double stepped(double t, double start, double after, double before) noexcept nogil

cdef class Source(Model):
    cdef public double c_port, Zc_port, p_port, q_port, cavity_volume, _start, _after, _before
    cdef void _impose(self, double t, double h) noexcept nogil

cdef class PressureSource(Source):
    pass

cdef class FlowSource(Source):
    cdef public bint _cavitating
    cdef public PortCavity _cavity
