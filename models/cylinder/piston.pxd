# The C declarations of models/cylinder/piston.py (Cython's augmenting .pxd).

from models.cylinder.friction cimport PistonFriction
from models.numerics cimport Ode, State, crossing, substep_count
from models.oil cimport effective_bulk_modulus

cdef enum:
    BREAKAWAY = 0
    VELOCITY = 1
    STOP = 2

cdef double _TOLERANCE
cdef int _MAX_EVENTS, _MAX_SUBSTEPS

cdef class PistonDynamics(Ode):
    cdef public double ap, m, inv_m, beta, ci, ce, va0, vb0, x_min, x_max, fs, b
    cdef public bint has_air, has_floor
    cdef public double liquid, air_fraction, exponent, atmospheric, floor
    cdef public PistonFriction friction
    cdef double ca0, dca, inv_za, cb0, dcb, inv_zb, force
    cdef public bint moving, stuck
    cdef public double d
    cdef int kind
    cdef double s0, limit, event_s
    cdef State e, event_y
    cdef public double y0, y1, y2, y3
    cdef void _waves(self, double ca0, double dca, double inv_za, double cb0, double dcb, double inv_zb,
                     double force) noexcept nogil
    cdef double _pressure(self, double s) noexcept nogil
    cdef double _modulus(self, double p) noexcept nogil
    cdef State _rhs(self, double s, State y) noexcept nogil
    cdef double _drive(self, State y) noexcept nogil
    cdef double _margin(self, State y) noexcept nogil
    cdef double _rate(self, State y) noexcept nogil
    cdef double _locate(self, int kind, double tau, double g0, double g1) except? -1.0 nogil
    cdef int _event(self, double s0, State y, State y1, double tau) except? -1 nogil
    cdef int _integrate(self, State y, bint stuck, double d, double h) except? -1 nogil
    cdef bint _finite(self) noexcept nogil
