# The C declarations of models/signal.py (Cython's augmenting .pxd).

from models.interface cimport KERNEL_CHECK, KERNEL_DONE, Model

cdef double _TWO_PI

cdef class SignalSource(Model):
    cdef public double y
    cdef int _kind
    cdef double _shape[8]
