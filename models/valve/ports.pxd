# The C declarations of models/valve/ports.py (Cython's augmenting .pxd).

from models.numerics cimport Ode, State, orifice_conductance, orifice_flow

cdef class PortPressures(Ode):
    cdef public double ga, gb, dp_t, kv, sa, sb, ca0, dca, iza, cb0, dcb, izb, p_A, p_B
    cdef public bint both
    cdef void _set(self, double kv, double sa, double sb, double ca0, double dca, double iza, double cb0,
                   double dcb, double izb) noexcept nogil
    cdef State _rhs(self, double s, State y) noexcept nogil
    cdef double _rate(self, State y) noexcept nogil
    cdef int _integrate(self, double pa, double pb, double h) noexcept nogil
    cdef int _both(self, double pa, double pb, double h) noexcept nogil
    cdef int _one(self, double gain, double p0, double source, double c0, double dc, double inv_z,
                  double h) noexcept nogil
