# Cython declarations of turbulence.py for its compiled build (fmus/kernels.py, docs/kernels.md):
# the turbulence generator becomes an extension type with C fields (a step reads no instance
# dictionary), and the one-lag Tustin coefficient a C function returning a C pair.
# Plain Python ignores this file; turbulence.py stays the one source of the code.
cdef (double, double) _lag(double time_constant, double h)

cdef class DrydenTurbulence:
    cdef public object params, outputs
    cdef double _b, _q_scale, _r_scale
    cdef object _intensity, _explicit, _generator, _block_array, _block, _key, _step_coefficients, _x, _n
    cdef Py_ssize_t _next_row
