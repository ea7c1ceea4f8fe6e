# The C declarations of models/controller.py (Cython's augmenting .pxd).

from models.interface cimport KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON, Model

cdef double _TOLERANCE

cdef class SampledController(Model):
    cdef public double reference, measurement, current, error, control
    cdef public double _t0, _tau, _T, _offset, _saturation, _noise_std
    cdef public long _next
    cdef public bint _first, _noisy
    cdef void _sample(self, double t) noexcept nogil
    cdef double _clamp(self, double u) noexcept nogil
    cdef double _law(self, double r, double c, double dt) noexcept nogil

cdef class PIDController(SampledController):
    cdef public double _s0, _s1, _d1, _integral, _Kp, _Ki, _Kd
    cdef public bint _incremental, _on_measurement

cdef class VSSController(SampledController):
    cdef public double _x1, _x2, _dt, x2, x3, sigma, _c1, _c2, _delta0, _layer, _alpha1, _beta1, _alpha2, _beta2
    cdef public int _order
