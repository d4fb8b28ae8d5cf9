# Cython declarations of delay.py for its compiled build (fmus/kernels.py, docs/kernels.md): the
# delay line becomes an extension type with C fields, so a push reads no instance dictionary.
# Plain Python ignores this file; delay.py stays the one source of the code.
cdef class DelayLine:
    cdef public double delay, sample_time  # s
    cdef Py_ssize_t _whole, _head  # whole samples of delay; index of the oldest kept sample
    cdef double _fraction  # fractional remainder of the delay (samples)
    cdef list _buffer  # the last _whole + 1 samples
    cpdef double push(self, double value) except? -1.0
