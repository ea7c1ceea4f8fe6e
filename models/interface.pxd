# The C declarations of models/interface.py for the compiled modules that cimport them (Cython's
# "augmenting .pxd"): the kernel's return codes and the model base's kernel, which the compiled
# models override.

cpdef enum:
    KERNEL_DONE = 0
    KERNEL_PYTHON = 1
    KERNEL_CHECK = 2

cdef double VACUUM_PA

cdef class Model:
    cdef dict __dict__
    cdef public int _noted
    cdef bint _newly_below_vacuum(self, double p, int port) noexcept nogil
    cdef int _kernel(self, double t, double h) noexcept nogil
    cdef void _refresh(self) noexcept nogil
