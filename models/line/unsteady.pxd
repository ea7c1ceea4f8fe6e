# The C declarations of models/line/unsteady.py (Cython's augmenting .pxd).

from models.line.friction cimport LineFriction
from models.numerics cimport numpy_sum

cdef class UnsteadyFriction(LineFriction):
    cdef public double g, b_sum, Bu
    cdef double[::1] _P
    cdef double[::1] _Q
    cdef double[::1] _D
    cdef double[:, ::1] _y
    cdef double[::1] _a
    cdef double[::1] _b
    cdef double[::1] _a2
    cdef void _end(self, Py_ssize_t i, double p_end, double q_end) noexcept nogil
    cdef double _dot_a2(self, Py_ssize_t i) noexcept nogil
