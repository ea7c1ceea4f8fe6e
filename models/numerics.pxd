# The C declarations of models/numerics.py (Cython's augmenting .pxd).

cdef double _TARGET

cpdef double orifice_flow(double k, double dp, double dp_t) noexcept nogil
cpdef double orifice_conductance(double k, double dp, double dp_t) noexcept nogil
cpdef int substep_count(double h, double rate, int limit) noexcept nogil

cdef class Crossing:
    cdef double _g(self, double s) except? -1.0 nogil

cdef class _Callable(Crossing):
    cdef dict __dict__

cpdef double crossing(Crossing event, double lo, double hi, double g_lo, double g_hi, double tol) except? -1.0 nogil

cdef double numpy_sum(double[::1] a) noexcept nogil
cdef double _pairwise(double[::1] a, Py_ssize_t start, Py_ssize_t n) noexcept nogil

ctypedef (double, double, double, double) State

cdef int _MAX_SUBSTEPS

cdef class Ode(Crossing):
    cdef public double fault_h, fault_rate
    cdef State end
    cdef State _rhs(self, double s, State y) noexcept nogil
    cdef double _rate(self, State y) noexcept nogil
    cdef State _rk4(self, double s, State y, double tau) noexcept nogil
    cdef int _solve(self, State y, double h) noexcept nogil

cdef class _CallableOde(Ode):
    cdef object f
    cdef int n
