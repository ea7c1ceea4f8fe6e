# The C declarations of models/valve/servovalve.py (Cython's augmenting .pxd).

from models.interface cimport KERNEL_CHECK, KERNEL_DONE, KERNEL_PYTHON, Model
from models.valve.metering cimport MeteredPorts
from models.valve.spool cimport Spool
from models.valve.edges cimport solve_port
from models.valve.ports cimport PortPressures
from models.waves cimport ArrivingWave

cpdef enum:
    NON_FINITE_INPUT = 1
    UNCONNECTED = 2
    TOO_STIFF = 3

cdef class Servovalve(Model):
    cdef public double i, c_A, Zc_A, c_B, Zc_B, c_P, Zc_P, c_T, Zc_T
    cdef public double p_A, q_A, p_B, q_B, p_P, q_P, p_T, q_T, x_v, cavity_volume_A, cavity_volume_B
    cdef public double _gain_A, _gain_B, _rated, _ki, _supply, _tank, _cdw, _root
    cdef public bint _metered, _thesis
    cdef public int _fault
    cdef public ArrivingWave _wave_A, _wave_B, _wave_P, _wave_T
    cdef public Spool spool
    cdef public MeteredPorts _metering
    cdef public PortPressures _ports
    cdef int _metered_kernel(self, double h) noexcept nogil
    cdef bint _port_pressures(self, double kv, double sa, double sb, double h) noexcept nogil
    cdef (bint, double) _port_pressure(self, double gain, double p0, double source, double c, double z, double c0,
                                       double dc, double inv_z, double kv, double h) noexcept nogil
