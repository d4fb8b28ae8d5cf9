# Cython declarations of core.py for its compiled build (fmus/kernels.py, docs/kernels.md): the
# environment model becomes an extension type, so an FMI step (step_block) calls its step and
# output writing as C functions and reads no instance dictionary.
# It cimports the ISA and the turbulence generator of its folder, so that a step calls them as C
# functions too. Plain Python ignores this file; core.py stays the one source of the code.
from .atmosphere cimport isa_values
from .turbulence cimport DrydenTurbulence
cimport cython

cdef Py_ssize_t _N_INPUTS

cdef class EnvironmentModel:
    cdef public object params
    cdef public DrydenTurbulence turbulence
    cdef public tuple output_values
    cdef tuple _wind
    cdef double _wind_shear, _wind_shear_altitude
    cpdef step(self, double altitude, double airspeed, double step_size)
    cpdef step_block(self, double[::1] values, double step_size)
    @cython.locals(outputs=tuple, i=Py_ssize_t)
    cpdef write_block(self, double[::1] values)
    cpdef _shear_wind(self, double altitude)
    cpdef _publish(self, tuple air, double airspeed)

cpdef block_view(double[::1] values)
