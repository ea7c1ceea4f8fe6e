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
