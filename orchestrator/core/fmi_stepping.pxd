# The C declarations of orchestrator/core/fmi_stepping.py (Cython's augmenting .pxd): the FMI 2.0
# functions the loop calls (fmi2Status and fmi2Boolean are ints, fmi2ValueReference unsigned int).

ctypedef int (*GetReal)(void *component, const unsigned int *vr, size_t n, double *value) noexcept nogil
ctypedef int (*SetReal)(void *component, const unsigned int *vr, size_t n, const double *value) noexcept nogil
ctypedef int (*DoStep)(void *component, double t, double h, int no_prior_state) noexcept nogil

cpdef enum:
    GET = 1
    SET = 2
    STEP = 3
