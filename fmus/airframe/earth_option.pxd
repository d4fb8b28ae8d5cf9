# Cython declarations of earth_option.py for its compiled build (fmus/kernels.py, docs/kernels.md):
# the flat Earth's geodetic outputs, computed every step, on C doubles (the start point's constants
# a C tuple). Plain Python ignores this file.
cimport cython
from libc cimport math as libm

cdef Py_ssize_t _X_N, _Y_E, _ALTITUDE, _V_NORTH, _FIRST, _GEODETIC_FIRST
cdef double TWO_PI

cdef class FlatGeodesy:
    cdef public object origin
    cdef public double gravity
    cdef (double, double, double, double, double, double) _constants
    @cython.locals(lat0=double, lon0=double, m=double, n_cos=double, a=double, e2=double,
                   lat=double, lon=double, sf=double, cf=double, sl=double, cl=double, n=double)
    cpdef tuple values(self, double x_n, double y_e, double altitude, double v_n, double v_e,
                       double v_d)
    @cython.locals(geodetic=tuple, i=Py_ssize_t)
    cpdef write_block(self, double[::1] values)

cpdef tuple output_values(model, FlatGeodesy geodesy)

cpdef block_view(double[::1] values)
