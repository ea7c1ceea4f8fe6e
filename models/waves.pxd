# The C declarations of models/waves.py (Cython's augmenting .pxd).

cdef class ArrivingWave:
    cdef public double previous
    cdef (double, double, double) _over_step(self, double c, double z, double h) noexcept nogil
