# Cython declarations of round_earth.py for its compiled build (fmus/kernels.py, docs/kernels.md),
# as core.pxd is for the flat core: the round-Earth model becomes an extension type whose ECI
# state and planet constants are C tuples, whose held inputs, loads at a state and mass properties
# are core.pxd's extension types (their checking and holding, and the RK4 stages, core.pxd's C
# functions), the derivative and the local frame C functions and the aircraft's load models
# C-level methods (aircraft.pxd); the ECEF -> geodetic conversion is compiled in its own module
# (common/earth.pxd), called once per RK4 step. Plain Python ignores this file.
cimport cython
from libc cimport math as libm
from .aircraft cimport Aerodynamics, Engine
from .core cimport (HeldInputs, LoadsAtState, Matrix, MassProperties, State, _advanced,
                    _rk4_step, matrix_of_quaternion, wind_axes_and_attitude)

cdef Py_ssize_t _N_INPUTS
cdef double TWO_PI

# The ECI state is a core.pxd `State` (13 doubles, the flat state's layout, so that core.pxd's RK4
# stages serve it): vx, vy, vz (m/s, ECI); p, q, r (rad/s); q0..q3 (body relative to ECI); x, y, z
# (m, ECI); or their time derivatives
# latitude, longitude, height, C_in row by row
ctypedef (double, double, double, double, double, double, double, double, double, double,
          double, double) LocalFrame
# the wind in ECI and the engine's altitude, held over an RK4 step
ctypedef (double, double, double, double) HeldFrame

@cython.locals(t0=double, t1=double, t2=double, t3=double, s=double, a=double, b=double, c=double,
               d=double)
cpdef (double, double, double, double) quaternion_from_matrix(
    double c11, double c12, double c13, double c21, double c22, double c23, double c31, double c32,
    double c33)
@cython.locals(a11=double, a12=double, a13=double, a21=double, a22=double, a23=double, a31=double,
               a32=double, a33=double, b11=double, b12=double, b13=double, b21=double, b22=double,
               b23=double, b31=double, b32=double, b33=double)
cpdef Matrix _product(Matrix a, Matrix b)
@cython.locals(a11=double, a12=double, a13=double, a21=double, a22=double, a23=double, a31=double,
               a32=double, a33=double)
cpdef Matrix _transposed(Matrix a)
@cython.locals(sf=double, cf=double, sl=double, cl=double, lam=double)
cpdef Matrix _ned_to_eci(double latitude, double longitude, double theta)

cdef class RoundEarthAirframeModel:
    cdef public object aircraft, initial, planet, origin
    cdef public double max_internal_step, time
    cdef State _state
    cdef HeldInputs _held
    cdef LoadsAtState _at_state  # overwritten by every _loads_at
    cdef MassProperties _mass
    # GM, 3/2 J2 a^2, omega_e, a, f
    cdef (double, double, double, double, double) _planet_data
    # the start point: latitude, longitude, M, N cos(latitude)
    cdef (double, double, double, double) _origin_data
    cdef HeldFrame _frame_held
    cdef (double, double) _output_height  # time, height of the last output_values
    cdef Aerodynamics _aerodynamics
    cdef Engine _engine
    cpdef set_inputs(self, inputs)
    cpdef step(self, inputs, double h)
    @cython.locals(n_sub=Py_ssize_t, i=Py_ssize_t, dt=double, t0=double)
    cpdef _advance(self, double h)
    @cython.locals(theta=double, c=double, s=double, px=double, py=double, lat=double, lon=double,
                   height=double, i11=double, i12=double, i13=double, i21=double, i22=double,
                   i23=double, i31=double, i32=double, i33=double)
    cdef LocalFrame _local_frame(self, State x, double time)
    @cython.locals(height=double, wn=double, we=double, wd=double, i11=double, i12=double,
                   i13=double, i21=double, i22=double, i23=double, i31=double, i32=double,
                   i33=double)
    cdef void _hold_frame(self)
    @cython.locals(x=State, k1=State, k2=State, k3=State, k4=State, half=double)
    cdef void _rk4(self, double dt)
    @cython.locals(vx=double, vy=double, vz=double, p=double, q=double, r=double, q0=double,
                   q1=double, q2=double, q3=double, px=double, py=double, pz=double,
                   held=HeldInputs, at=LoadsAtState, wix=double, wiy=double, wiz=double,
                   height=double, omega=double,
                   c11=double, c12=double, c13=double, c21=double, c22=double, c23=double,
                   c31=double, c32=double, c33=double, ax=double, ay=double, az=double,
                   u_r=double, v_r=double, w_r=double)
    cdef LoadsAtState _loads_at(self, State x, HeldFrame frame)
    @cython.locals(vx=double, vy=double, vz=double, p=double, q=double, r=double, q0=double,
                   q1=double, q2=double, q3=double, px=double, py=double, pz=double,
                   at=LoadsAtState, j=MassProperties, m=double, gm=double, j2_a2=double,
                   sx=double, sy=double, sz=double, r2=double, mu_r3=double, k=double, zz=double,
                   radial=double, dp=double, dq=double, dr=double)
    cdef State _evaluate(self, State x)
    @cython.locals(x=State, c_in=Matrix, frame=HeldFrame, vx=double, vy=double, vz=double,
                   p=double, q=double, r=double, q0=double, q1=double, q2=double, q3=double,
                   px=double, py=double, pz=double, lat=double, lon=double, height=double,
                   omega=double, c=double, s=double, i11=double, i12=double, i13=double, i21=double,
                   i22=double, i23=double, i31=double, i32=double, i33=double, c11=double,
                   c12=double, c13=double, c21=double, c22=double, c23=double, c31=double,
                   c32=double, c33=double, wn=double, we=double, wd=double, at=LoadsAtState,
                   speed=double, fx=double, fy=double, fz=double, lift=double, drag=double,
                   side=double, gamma=double, mu=double, chi=double, phi=double, theta=double,
                   psi=double, ax=double, ay=double, az=double, v_n=double, v_e=double,
                   v_d=double, u=double, v=double, w=double, m=double, f_x=double, f_y=double,
                   f_z=double, gx=double, gy=double, gz=double, g_n=double, g_e=double, g_d=double,
                   r2=double, mu_r3=double, k=double, zz=double, radial=double, x_n=double,
                   y_e=double, n0=double, n1=double, n2=double, n3=double)
    cpdef tuple output_values(self)
    cpdef step_block(self, double[::1] values, double h)
    @cython.locals(outputs=tuple, i=Py_ssize_t)
    cpdef write_block(self, double[::1] values)

cpdef block_view(double[::1] values)
