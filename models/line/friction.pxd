# The C declarations of models/line/friction.py for the compiled line (Cython's augmenting .pxd).

cdef class LineFriction:
    cdef dict __dict__
    cdef public double B, Bm, Zc, wave_a, wave_b, cavity_volume
    cdef void _advance(self, double pa, double qa, double pb, double qb) noexcept nogil
    cdef double _node_pressure(self, Py_ssize_t i) noexcept nogil

cdef class SteadyFriction(LineFriction):
    cdef public double alpha
    cdef double[::1] _u
    cdef double[::1] _w

cdef class NoFriction(SteadyFriction):
    pass
