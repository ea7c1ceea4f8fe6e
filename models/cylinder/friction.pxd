# The C declarations of models/cylinder/friction.py (Cython's augmenting .pxd).

cdef class PistonFriction:
    cdef public double breakaway_force, damping
    cdef double _net(self, double direction, double drive, double v) noexcept nogil
    cdef double _force(self, bint stuck, double drive, double v, double direction) noexcept nogil
    cdef double _static(self, double drive) noexcept nogil

cdef class CoulombStiction(PistonFriction):
    cdef public double coulomb_force, viscous

cdef class StribeckFriction(PistonFriction):
    cdef public double coulomb_force, viscous, velocity, exponent, drop, _u_max
    cdef double _stribeck(self, double v) noexcept nogil
    cdef double _ratio(self, double v) noexcept nogil
