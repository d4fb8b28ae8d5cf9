# Cython declarations of core.py for its compiled build (fmus/kernels.py, docs/kernels.md): the C
# types of core.py's hot code, so that core.py reads as the physics. The airframe model becomes an
# extension type whose state and stage derivatives are C tuples (structs of doubles), whose held
# inputs, loads at a state and mass properties are extension types with C double fields, whose
# derivative and RK4 stages are C functions, and which calls the aircraft's load models through
# their C-level methods (aircraft.pxd): one RK4 step makes no Python call and builds no Python
# object. Plain Python ignores this file; core.py stays the one source of the code.
cimport cython
from libc cimport math as libm  # core.py's `libm.sqrt` etc.: C calls (the same C library's functions)
from .aircraft cimport Aerodynamics, Engine

# u, v, w (m/s); p, q, r (rad/s); q0, q1, q2, q3; x_N, y_E, z_D (m); or their time derivatives
ctypedef (double, double, double, double, double, double, double, double, double, double,
          double, double, double) State
# a 3x3 matrix row by row
ctypedef (double, double, double, double, double, double, double, double, double) Matrix

# set_inputs' bounds, read from BOUNDED_INPUTS at import (core.py): C doubles
cdef Py_ssize_t _N_INPUTS
cdef double _DENSITY_MIN, _SPEED_OF_SOUND_MIN, _THROTTLE_MIN, _THROTTLE_MAX

@cython.locals(a0=double, a1=double, a2=double, a3=double)
cpdef Matrix matrix_of_quaternion(double q0, double q1, double q2, double q3)
cpdef (double, double, double) euler_321(double c11, double c12, double c13, double c23, double c33)

# The RK4 stages; cpdef, so that round_earth.py imports them (its ECI state has this layout) and
# calls them as C functions through round_earth.pxd's cimport.
@cython.locals(u=double, v=double, w=double, p=double, q=double, r=double, q0=double, q1=double,
               q2=double, q3=double, x_n=double, y_e=double, z_d=double, du=double, dv=double,
               dw=double, dp=double, dq=double, dr=double, dq0=double, dq1=double, dq2=double,
               dq3=double, dx_n=double, dy_e=double, dz_d=double)
cpdef State _advanced(State x, double h, State d)
@cython.locals(slope=State, u=double, v=double, w=double, p=double, q=double, r=double,
               q0=double, q1=double, q2=double, q3=double, x_n=double, y_e=double, z_d=double,
               norm=double)
cpdef State _rk4_step(State x, State k1, State k2, State k3, State k4, double dt)

cdef class HeldInputs:
    cdef public double aileron, elevator, rudder, nozzle_yaw, nozzle_pitch, thrust, throttle
    cdef public double turbulence_u, turbulence_v, turbulence_w, gust_p, gust_q, gust_r
    cdef public double wind_north, wind_east, wind_down, density, speed_of_sound
    cdef public double thrust_axis_x, thrust_axis_y, thrust_axis_z
    cdef public double thrust_arm_l, thrust_arm_m, thrust_arm_n
    # called by both Earth models' set_inputs (core.py, round_earth.py) as a C method
    @cython.locals(da=double, de=double, dr=double, dy=double, dz=double, thrust=double,
                   tu=double, tv=double, tw=double, pg=double, qg=double, rg=double,
                   wn=double, we=double, wd=double, rho=double, speed_of_sound=double,
                   throttle=double)
    cpdef hold(self, aircraft, inputs)
    cpdef hold_block(self, aircraft, double[::1] values)
    cpdef _hold(self, aircraft, double da, double de, double dr, double dy, double dz,
                double thrust, double tu, double tv, double tw, double pg, double qg, double rg,
                double wn, double we, double wd, double rho, double speed_of_sound,
                double throttle)
    cpdef tuple values(self)

cdef class LoadsAtState:
    cdef public double c11, c12, c13, c21, c22, c23, c31, c32, c33
    cdef public double airspeed, alpha, beta, cos_alpha, sin_alpha, cos_beta, sin_beta
    cdef public double aero_x, aero_y, aero_z, aero_l, aero_m, aero_n
    cdef public double thrust_x, thrust_y, thrust_z, thrust_l, thrust_m, thrust_n
    # called by both Earth models' _loads_at (core.py, round_earth.py) as a C method
    @cython.locals(vxz=double, speed=double, ca=double, sa=double, cb=double, sb=double,
                   beta=double, alpha=double, t_e=double)
    cdef void air_data_and_loads(self, HeldInputs held, Aerodynamics aerodynamics, Engine engine,
                                 double u_r, double v_r, double w_r, double p, double q, double r,
                                 double altitude)

cdef class MassProperties:
    cdef public double mass, ixx, iyy, izz, ixz, inv_xx, inv_yy, inv_xz, inv_zz
    # called by both Earth models' _evaluate as a C method
    @cython.locals(hx=double, hy=double, hz=double, mx=double, my=double, mz=double)
    cdef (double, double, double) angular_acceleration(self, LoadsAtState at, double p, double q,
                                                       double r)

# both Earth models' output_values (round_earth.pxd cimports it)
@cython.locals(ca=double, sa=double, cb=double, sb=double, fx=double, fy=double, fz=double,
               drag=double, side=double, lift=double, w11=double, w12=double, w13=double,
               w23=double, w33=double, mu=double, gamma=double, chi=double, phi=double,
               theta=double, psi=double)
cpdef (double, double, double, double, double, double, double, double, double) wind_axes_and_attitude(
    LoadsAtState at, double c11, double c12, double c13, double c21, double c22, double c23,
    double c31, double c32, double c33)

cdef class AirframeModel:
    cdef public object aircraft, initial
    cdef public double gravity, max_internal_step, time
    cdef State _state
    cdef HeldInputs _held
    cdef LoadsAtState _at_state  # overwritten by every _loads_at
    cdef MassProperties _mass
    cdef Aerodynamics _aerodynamics
    cdef Engine _engine
    # called from Python (the facade, trim, linearisation) and from step as C methods
    cpdef set_inputs(self, inputs)
    cpdef step(self, inputs, double h)
    @cython.locals(n_sub=Py_ssize_t, dt=double)
    cpdef _advance(self, double h)
    @cython.locals(u=double, v=double, w=double, p=double, q=double, r=double, q0=double,
                   q1=double, q2=double, q3=double, z_d=double, held=HeldInputs, at=LoadsAtState,
                   c11=double, c12=double, c13=double, c21=double, c22=double, c23=double,
                   c31=double, c32=double, c33=double, wn=double, we=double, wd=double,
                   u_r=double, v_r=double, w_r=double)
    cdef LoadsAtState _loads_at(self, State x)
    @cython.locals(u=double, v=double, w=double, p=double, q=double, r=double, q0=double,
                   q1=double, q2=double, q3=double, at=LoadsAtState, j=MassProperties,
                   m=double, g=double, dp=double, dq=double, dr=double)
    cdef State _evaluate(self, State x)
    @cython.locals(half=double, x=State, k1=State, k2=State, k3=State, k4=State)
    cdef void _rk4(self, double dt)
    @cython.locals(u=double, v=double, w=double, z_d=double, at=LoadsAtState,
                   c11=double, c12=double, c13=double, c21=double, c22=double, c23=double,
                   c31=double, c32=double, c33=double, fx=double, fy=double, fz=double,
                   speed=double, m=double, g=double, lift=double, drag=double, side=double,
                   gamma=double, mu=double, chi=double, phi=double, theta=double, psi=double)
    cpdef tuple output_values(self)
    cpdef step_block(self, double[::1] values, double h)
    @cython.locals(outputs=tuple, i=Py_ssize_t)
    cpdef write_block(self, double[::1] values)

cpdef block_view(double[::1] values)
