# The C declarations of models/cylinder/model.py (Cython's augmenting .pxd).

from models.cavitation cimport lumped_cavity
from models.cylinder.friction cimport PistonFriction
from models.interface cimport KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON, Model
from models.cylinder.piston cimport PistonDynamics, State
from models.waves cimport ArrivingWave

cpdef enum:
    NON_FINITE_INPUT = 1
    UNCONNECTED = 2
    TOO_STIFF = 3
    NON_FINITE_STATE = 4

cdef class Cylinder(Model):
    cdef public double c_A, Zc_A, c_B, Zc_B, F_ext
    cdef public double p_A, q_A, p_B, q_B, x, v, F_friction, cavity_volume_A, cavity_volume_B
    cdef public double x_max, x_min, direction, _s_A, _s_B, _cavity_stiffness
    cdef public bint stuck, _has_floor
    cdef public int _fault
    cdef public ArrivingWave _wave_A, _wave_B
    cdef public PistonFriction friction
    cdef public PistonDynamics _piston
    cdef (double, double) _cavities(self) noexcept nogil
