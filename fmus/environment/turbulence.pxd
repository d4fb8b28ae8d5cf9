# Cython declarations of turbulence.py for its compiled build (fmus/kernels.py, docs/kernels.md):
# the turbulence generator becomes an extension type with C fields (a step reads no instance
# dictionary), and the functions of a step are C functions, called as such within the module
# (the one-lag Tustin coefficient `_lag` returns a C pair).
# Plain Python ignores this file; turbulence.py stays the one source of the code.
from libc cimport math as libm  # turbulence.py's `libm.sqrt`, `libm.pow`: C calls (the same C library's)
cdef (double, double) _lag(double time_constant, double h)
cpdef double _interpolate(double x, tuple xs, tuple ys) except? -1.0
cpdef tuple _low_altitude_scales(double h_ft, intensity)
cpdef tuple _medium_high_scales(double h_ft, intensity)
cpdef tuple _scale_values(double altitude, intensity)
cpdef tuple _filter_constants(object scales, double airspeed, double wingspan)
cpdef tuple _tustin(object filters, double h)
cpdef tuple _advance(object x, object n_old, object n_new, object c)

cdef class DrydenTurbulence:
    cdef public object params, outputs
    cdef double _b, _q_scale, _r_scale
    cdef object _intensity, _explicit, _generator, _block_array, _block, _key, _step_coefficients, _x, _n
    cdef Py_ssize_t _next_row
    cpdef output_values(self, x)
    cpdef _retune(self, tuple key)
