# The C declarations of models/valve/edges.py (Cython's augmenting .pxd).

from models.numerics cimport State, orifice_conductance, orifice_flow

cpdef enum:
    A = 0
    B = 1
    P = 2
    T = 3

cdef double _NEWTON_TOLERANCE

cpdef double solve_port(double c, double z, double k_in, double p_in, double k_out, double p_out, double dp_t,
                        double guess) noexcept nogil

cdef class Edges:
    cdef public double coefficient, underlap, leakage, dp_t
    cdef (double, double) _coefficients(self, double x_v) noexcept nogil
    cdef State _flows(self, double k1, double k2, State p) noexcept nogil
    cdef State _conductances(self, double k1, double k2, State p) noexcept nogil
    cdef double _port(self, int node, double c, double z, double k1, double k2, State p) noexcept nogil
