# Cython declarations of fly_block.py for its compiled build (fmus/kernels.py, asked for by this
# package's __init__): the bus (a float64 array; passed on to step_all as the object it is, so
# that in_process_stepping's own view reaches it), the command values, stop bounds, record block
# and state as typed memoryviews of numpy arrays, the loop indices C integers, so that
# a block's steps run in C between the calls of step_all. Plain Python ignores this file.
cimport cython


@cython.locals(n_commands=Py_ssize_t, n_checks=Py_ssize_t, n_columns=Py_ssize_t, row=Py_ssize_t,
               k=Py_ssize_t, j=Py_ssize_t, c=Py_ssize_t, i=Py_ssize_t, t=double, value=double,
               recorded=bint, nan=bint, failed=int, source=object,
               values="double[::1]")
cpdef int fly(object step_all, tuple entries, object bus, bint jacobi, double t0, double h,
              Py_ssize_t first, Py_ssize_t last, Py_ssize_t decimation,
              Py_ssize_t[::1] command_positions, double[:, ::1] command_values,
              Py_ssize_t[::1] check_positions, double[::1] below, double[::1] above,
              signed char[::1] inclusive, Py_ssize_t[::1] sources, object gather,
              double[:, ::1] block, Py_ssize_t[::1] state, int[::1] interrupted,
              bint stop_on_nan) except? -2
