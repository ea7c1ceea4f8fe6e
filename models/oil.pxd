# The C declarations of models/oil.py (Cython's augmenting .pxd).

cdef double _MINIMUM

cpdef double effective_bulk_modulus(double p, double liquid, double air_fraction, double exponent,
                                    double atmospheric) noexcept nogil
