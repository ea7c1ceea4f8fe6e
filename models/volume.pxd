# The C declarations of models/volume.py (Cython's augmenting .pxd).

from models.interface cimport KERNEL_DONE, KERNEL_PYTHON, Model
from models.oil cimport effective_bulk_modulus

cdef class Volume(Model):
    cdef public double p_a, q_a, p_b, q_b, _c_a, _c_b, Zc_a, Zc_b, h, _step_per_volume, _ended_at
    cdef public bint _has_air, _stepped
    cdef public double _liquid, _fraction, _exponent, _atmospheric
