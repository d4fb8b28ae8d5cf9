# Cython declarations of core.py for its compiled build (fmus/kernels.py, docs/kernels.md): one
# actuator channel becomes an extension type with C fields, so a step reads no instance dictionary
# (CPython 3.11's own attribute caches beat Cython's generic attribute access on a plain class).
# Plain Python ignores this file; core.py stays the one source of the code.
cdef class ActuatorChannel:
    cdef public object params
    cdef public str delay_model
    cdef public double max_internal_step
    cdef object _a, _b, _acceleration, _maps, _delay_line, _plan, _x
    cdef double _rest_input
    cdef bint _uses_delay_line
