# Cython declarations of core.py for its compiled build (fmus/kernels.py, docs/kernels.md): one IMU
# axis becomes an extension type with C fields, so a step reads no instance dictionary (CPython
# 3.11's own attribute caches beat Cython's generic attribute access on a plain class).
# Plain Python ignores this file; core.py stays the one source of the code.
cdef class SensorAxis:
    cdef public object params, block_size
    cdef public str axis, input_name
    cdef public double sample_period, scale_factor, measured, bias_truth
    cdef object _rng, _a, _b, _c, _x, _h, _ad, _bd, _errors, _draws, _measurement_delay, _bias_delay
    cdef double _d, _sample, _sample_bias, _initial_bias
    cdef Py_ssize_t _order, _steps_per_sample, _steps_to_sample
    cdef bint _consumed
