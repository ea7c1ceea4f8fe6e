# The C declarations of models/valve/metering.py (Cython's augmenting .pxd).

from models.cavitation cimport lumped_cavity
from models.numerics cimport Ode, State
from models.oil cimport effective_bulk_modulus
from models.valve.edges cimport A, B, P, T, Edges

cdef class MeteredPorts(Ode):
    cdef public Edges edges
    cdef public tuple volumes, gains, states, algebraic
    cdef public object air, floor
    cdef public double bulk_modulus
    cdef public bint connected_P, connected_T
    cdef public State liquid, pressures
    cdef State _gain, _volume, _c0, _dc, _iz, _c, _z
    cdef bint _alg_A, _alg_B, _has_air, _has_floor, _held
    cdef double _scale, _beta_l, _fraction, _exponent, _p_atm, _floor, _cavity_stiffness
    cdef double _x0, _dx, _a, _k1, _k2, _w1, _w2
    cdef State _rhs(self, double s, State y) noexcept nogil
    cdef double _rate(self, State y) noexcept nogil
    cdef void _set_waves(self, State c0, State dc, State iz, State c, State z) noexcept nogil
    cdef int _advance(self, double x0, double x1, State p, double h) noexcept nogil
    cdef int _segment(self, State y, double x0, double dx, double a, double span) noexcept nogil
    cdef double _pressure(self, double gain, double s, double p) noexcept nogil
    cdef void _pressures(self, State y) noexcept nogil
    cdef (double, double) _nodes(self, double s, State y) noexcept nogil
    cdef double _derivative(self, double gain, double net, double c0, double dc, double iz, double p,
                            double s) noexcept nogil
    cdef double _cavity(self, int node) noexcept nogil
