# Cython declarations of core.py for its compiled build (fmus/kernels.py, docs/kernels.md): one IMU
# axis and the IMU become extension types with C fields, so a step reads no instance dictionary
# (CPython 3.11's own attribute caches beat Cython's generic attribute access on a plain class),
# and the IMU calls the axes' steps as C functions; the locals of the step path are C doubles.
# Plain Python ignores this file; core.py stays the one source of the code.
cimport cython

@cython.locals(bias=double, w=double)
cpdef list gauss_markov_recursion(double phi, double drive, list unit_draws, double last_bias)

cdef class SensorAxis:
    cdef public object params, block_size
    cdef public str axis, input_name, measured_name, bias_name, scale_factor_name
    cdef public double sample_period, scale_factor, measured, bias_truth
    cdef object _rng, _a, _b, _c, _x, _ad, _bd, _errors
    cdef list _sample_history, _bias_history  # the delay rings: the last T/h + 1 samples, biases
    cdef list _biases, _noises  # b_m, n_m of the current noise block
    cdef double _d, _h, _sample, _sample_bias, _initial_bias  # _h: the step size (s), NaN before the first
    cdef Py_ssize_t _order, _steps_per_sample, _steps_to_sample, _next_draw, _history_head
    cdef bint _consumed
    @cython.locals(u=double, a00=double, a01=double, a10=double, a11=double, b0=double,
                   b1=double, c0=double, c1=double, x0=double, x1=double, z=double, bias=double,
                   noise=double, head=Py_ssize_t)
    cpdef step(self, double true_input, double h)

cdef class InertialMeasurementUnit:
    cdef public tuple axes
    @cython.locals(k=Py_ssize_t)
    cpdef step_block(self, double[::1] values, double h)
    @cython.locals(k=Py_ssize_t, n=Py_ssize_t)
    cpdef write_block(self, double[::1] values)

cpdef block_view(double[::1] values)
