# Cython declarations of core.py for its compiled build (fmus/kernels.py, docs/kernels.md): the
# actuator channel and the system become extension types with C fields, so a step reads no
# instance dictionary, and the system calls the channels' steps as C functions.
# Plain Python ignores this file; core.py stays the one source of the code.
cimport cython

cdef class ActuatorChannel:
    cdef public object params
    cdef public str delay_model, command_name, position_name, rate_name
    cdef public double max_internal_step
    cdef readonly double position, rate  # rad or N; rad/s or N/s
    cdef object _a, _b, _acceleration, _maps, _delay_line
    cdef double _delay_state, _rest_input, _low, _high, _gain, _rate_limit
    cdef double _step_size, _substep_size  # s: the planned communication step and its sub-step
    cdef Py_ssize_t _substeps
    cdef double _a_zz, _a_xz, _a_xx, _a_xv, _a_vz, _a_vx, _a_vv  # Ad(sub-step), row-major
    cdef bint _uses_delay_line
    cpdef step(self, double command, double h)
    cpdef _plan(self, double h)
    cpdef double _delayed(self, double u, double dt) except? -1.0
    cpdef _substep(self, double u, double dt)

cdef class ActuatorSystem:
    cdef public tuple channels
    @cython.locals(k=Py_ssize_t)
    cpdef step_block(self, double[::1] values, double h)
    @cython.locals(k=Py_ssize_t, n=Py_ssize_t)
    cpdef write_block(self, double[::1] values)

cpdef block_view(double[::1] values)
