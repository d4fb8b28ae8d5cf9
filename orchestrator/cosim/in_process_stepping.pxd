# Cython declarations of in_process_stepping.py for its compiled build (fmus/kernels.py,
# IN_PROCESS_MODULES): the bus and each facade's values block typed memoryviews of C doubles and
# the loop indices C integers, so that a value is copied between them as a C double. Plain Python
# ignores this file; in_process_stepping.py stays the one source.
cimport cython


cpdef block_view(double[::1] values)


@cython.locals(k=Py_ssize_t, i=Py_ssize_t, values="double[::1]", answer=object,
               input_slots=tuple, input_sources=tuple, slots=tuple, positions=tuple)
cpdef int step_all(tuple components, double[::1] source, double[::1] bus, double t, double h,
                   bint recorded) except? -2
