# The C declarations of orchestrator/core/stepping.py (Cython's augmenting .pxd): the kernels'
# entry points (models/interface.py, Model.kernel).

ctypedef int (*StepFunction)(void *model, double t, double h) noexcept nogil
ctypedef void (*RefreshFunction)(void *model) noexcept nogil
