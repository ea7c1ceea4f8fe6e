# The C declarations of models/cavitation.py (Cython's augmenting .pxd).

cpdef double lumped_cavity(double volume, double s, double p_v, double stiffness) noexcept nogil
