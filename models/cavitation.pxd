# The C declarations of models/cavitation.py (Cython's augmenting .pxd).

from models.waves cimport port_flow, port_pressure

cpdef double lumped_cavity(double volume, double s, double p_v, double stiffness) noexcept nogil

cdef class PortCavity:
    cdef public double p_v, volume
    cdef (double, double) _start(self, double c, double z, double q) noexcept nogil
    cdef (double, double) _step(self, double c, double z, double q, double h) noexcept nogil
