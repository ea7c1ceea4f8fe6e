# The C declarations of models/line/moc.py (Cython's augmenting .pxd).

from models.interface cimport KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON, Model
from models.line.friction cimport LineFriction

cdef class Line(Model):
    cdef public double p_a, q_a, p_b, q_b, Zc_a, Zc_b, _c_a, _c_b, _p_ends, p_mid, cavity_volume, h, B, Bm
    cdef public int sections
    cdef public bint _fast, _stepped
    cdef LineFriction _steady
