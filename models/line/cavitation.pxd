# The C declarations of models/line/cavitation.py (Cython's augmenting .pxd).

from models.line.friction cimport SteadyFriction
from models.numerics cimport numpy_sum

cdef class VapourCavities(SteadyFriction):
    cdef public double p_v, compliance, two_alpha
    cdef double[::1] _P
    cdef double[::1] _volume
    cdef double[::1] _e

cdef class SteadyFrictionCavities(VapourCavities):
    pass

cdef class NoFrictionCavities(VapourCavities):
    pass
