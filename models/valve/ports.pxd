# The C declarations of models/valve/ports.py (Cython's augmenting .pxd).

from models.numerics cimport orifice_conductance, orifice_flow, substep_count

cdef int _MAX_SUBSTEPS

cdef class PortPressures:
    cdef public double ga, gb, dp_t, kv, sa, sb, ca0, dca, iza, cb0, dcb, izb, p_A, p_B, fault_h, fault_rate
    cdef public bint both
    cdef void _set(self, double kv, double sa, double sb, double ca0, double dca, double iza, double cb0,
                   double dcb, double izb) noexcept nogil
    cdef (double, double) _rhs(self, double s, double pa, double pb) noexcept nogil
    cdef double _rate(self, double pa, double pb) noexcept nogil
    cdef (double, double) _rk4(self, double s, double pa, double pb, double tau) noexcept nogil
    cdef int _integrate(self, double pa, double pb, double h) noexcept nogil
    cdef int _both(self, double pa, double pb, double h) noexcept nogil
    cdef int _one(self, double gain, double p0, double source, double c0, double dc, double inv_z,
                  double h) noexcept nogil
