# The C declarations of models/valve/spool.py (Cython's augmenting .pxd).

from models.numerics cimport Crossing, crossing

ctypedef (double, double, double, double) Matrix

cdef double _TOLERANCE, _ANGLE, _NO_CONTACT

cdef class Spool(Crossing):
    cdef public double gain, rated_current, null_bias, half_play, stroke, played, x
    cdef public bint thesis, moving
    cdef double _command(self, double current) noexcept nogil
    cdef (double, double) _advance(self, double current, double h) noexcept nogil

cdef class FirstOrderSpool(Spool):
    cdef public double time_constant, _h, _decay
    cdef (double, double) _advance(self, double current, double h) noexcept nogil

cdef class SecondOrderSpool(Spool):
    cdef public double wn, zeta, v, _h
    cdef public Matrix _phi
    cdef double _ex, _ev, _ec, _side
    cdef bint _velocity
    cdef (double, double) _advance(self, double current, double h) noexcept nogil
    cdef double _g(self, double s) except? -1.0 nogil
    cdef Matrix _propagator(self, double s) noexcept nogil
    cdef (double, double) _free(self, double x, double v, double c, double s) noexcept nogil
    cdef (double, double) _with_stop(self, double x, double v, double c, double h) noexcept nogil
    cdef double _first_contact(self, double x, double v, double c, double span) noexcept nogil
