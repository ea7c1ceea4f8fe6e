# The C declarations of models/waves.py (Cython's augmenting .pxd).

cpdef double port_flow(double c, double p, double z) noexcept nogil
cpdef double port_pressure(double c, double z, double q) noexcept nogil

cdef class ArrivingWave:
    cdef public double previous
    cdef (double, double, double) _over_step(self, double c, double z, double h) noexcept nogil
