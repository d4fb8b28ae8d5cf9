"""Linearisation and modes (orchestrator/analysis/linearize.py): Jacobians against analytic stability and
control derivatives, modes against the classical approximations, the linear model against the
nonlinear co-simulation, the actuator-augmented model against the Actuators FMU, exports."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from f16sim.fmus.airframe.aircraft_data import F16_DOCUMENT as AC
from f16sim.fmus.airframe.aircraft_data import STANDARD_GRAVITY as G
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.orchestrator.cli import main
from f16sim.orchestrator.analysis.linearize import linearize, modes, with_actuators
from f16sim.orchestrator.cosim.master import simulate
from f16sim.orchestrator.analysis.trim import FlightCondition, trim
from scipy.io import loadmat
from scipy.signal import lsim
from flight_references import short_period_approximation

V, H = 200.0, 1000.0
# Jacobian tolerance: the Richardson error estimate is ~1e-11 of each row's largest entry
# (truncation (1e-5)^4 after the combination, round-off 1e-16 / 1e-5); 1e-8 is a safe margin and
# still far below any physical approximation this suite makes.
JACOBIAN_RTOL = 1e-8


@pytest.fixture(scope="module")
def level():
    result = trim(FlightCondition(V, H))
    return result, linearize(result)


def entry(lin, row: str, column: str) -> float:
    names = lin.state_names
    j = names.index(column) if column in names else lin.input_names.index(column)
    matrix = lin.A if column in names else lin.B
    return matrix[names.index(row), j]


def test_the_step_check_reports_an_accurate_jacobian(level):
    _, lin = level
    assert set(lin.accuracy) == {"A", "B", "C", "D"}
    assert max(lin.accuracy.values()) < JACOBIAN_RTOL


def test_control_derivatives_equal_their_analytic_values(level):
    """B against the equations: dq'/dde = qbar S c Cm_de / Iyy, the elevator's lift and drag
    resolved into body axes, du'/dT = 1/m, the nozzle's pitch moment -x_E T / Iyy, aileron and
    rudder moments through J^-1 (Ixz couples roll and yaw)."""
    trim_result, lin = level
    a, T = trim_result.alpha, trim_result.controls["thrust"]
    de = trim_result.controls["elevator"]
    qs = 0.5 * trim_result.density * V * V * AC.wing_area
    m, c, b = AC.mass, AC.mean_chord, AC.wing_span
    delta = AC.Ixx * AC.Izz - AC.Ixz ** 2
    i11, i13, i33 = AC.Izz / delta, AC.Ixz / delta, AC.Ixx / delta
    s = math.copysign(1.0, de)
    expected = {
        ("q", "elevator"): qs * c * AC.Cm_de / AC.Iyy,
        ("w", "elevator"): -qs * (AC.CL_de * math.cos(a) + AC.CD_de * s * math.sin(a)) / m,
        ("u", "elevator"): qs * (AC.CL_de * math.sin(a) - AC.CD_de * s * math.cos(a)) / m,
        ("u", "thrust"): AC.nozzle_loss / m,
        ("w", "nozzle_pitch"): AC.nozzle_loss * T / m,
        ("q", "nozzle_pitch"): -AC.engine_x * AC.nozzle_loss * T / AC.Iyy,
        ("p", "aileron"): qs * b * (i11 * AC.Cl_da + i13 * AC.Cn_da),
        ("r", "aileron"): qs * b * (i13 * AC.Cl_da + i33 * AC.Cn_da),
        ("v", "rudder"): qs * AC.CY_dr / m,
        ("p", "rudder"): qs * b * (i11 * AC.Cl_dr + i13 * AC.Cn_dr),
        ("r", "rudder"): qs * b * (i13 * AC.Cl_dr + i33 * AC.Cn_dr),
    }
    for (row, column), value in expected.items():
        assert entry(lin, row, column) == pytest.approx(value, rel=JACOBIAN_RTOL), (row, column)


def test_pitch_and_lateral_stability_derivatives_equal_their_analytic_values(level):
    """A against the dimensional stability derivatives of the body-axis equations linearised by
    hand about straight level flight (beta = p = q = r = phi = 0, u0 = V cos alpha, w0 = V sin alpha):
      q' row:  dq'/dq = rho V S c^2 Cm_q / (4 Iyy),  dq'/dw = qbar S c Cm_alpha cos(alpha) / (V Iyy),
               dq'/du = -qbar S c Cm_alpha sin(alpha) / (V Iyy)  (Cm = 0 at the trim),
      v' row:  (qbar S CY_beta - D) / (m V),  rho V S b CY_p / (4 m) + w0,  rho V S b CY_r / (4 m) - u0,
               g cos(theta),
      p', r':  J^-1 [L, N] with L_v = qbar S b Cl_beta / V, L_p = rho V S b^2 Cl_p / 4, ...,
      phi':    1 (p), tan(theta) (r).
    The lateral-longitudinal coupling blocks vanish (symmetric flight): below 1e-12."""
    trim_result, lin = level
    a, theta, rho = trim_result.alpha, trim_result.theta, trim_result.density
    qs = 0.5 * rho * V * V * AC.wing_area
    m, c, b, S = AC.mass, AC.mean_chord, AC.wing_span, AC.wing_area
    delta = AC.Ixx * AC.Izz - AC.Ixz ** 2
    i11, i13, i33 = AC.Izz / delta, AC.Ixz / delta, AC.Ixx / delta
    drag = qs * (AC.CD0 + AC.CD_alpha2 * a * a + AC.CD_de * abs(trim_result.controls["elevator"]))
    rate = rho * V * S * b * b / 4
    L = {"v": qs * b * AC.Cl_beta / V, "p": rate * AC.Cl_p, "r": rate * AC.Cl_r}
    N = {"v": qs * b * AC.Cn_beta / V, "p": rate * AC.Cn_p, "r": rate * AC.Cn_r}
    expected = {
        ("q", "q"): rho * V * S * c * c * AC.Cm_q / (4 * AC.Iyy),
        ("q", "w"): qs * c * AC.Cm_alpha * math.cos(a) / (V * AC.Iyy),
        ("q", "u"): -qs * c * AC.Cm_alpha * math.sin(a) / (V * AC.Iyy),
        ("v", "v"): (qs * AC.CY_beta - drag) / (m * V),
        ("v", "p"): rho * V * S * b * AC.CY_p / (4 * m) + V * math.sin(a),
        ("v", "r"): rho * V * S * b * AC.CY_r / (4 * m) - V * math.cos(a),
        ("v", "phi"): G * math.cos(theta),
        ("phi", "p"): 1.0,
        ("phi", "r"): math.tan(theta),
        **{("p", k): i11 * L[k] + i13 * N[k] for k in "vpr"},
        **{("r", k): i13 * L[k] + i33 * N[k] for k in "vpr"},
    }
    for (row, column), value in expected.items():
        assert entry(lin, row, column) == pytest.approx(value, rel=JACOBIAN_RTOL), (row, column)
    lon = [lin.state_names.index(s) for s in ("u", "w", "q", "theta", "altitude")]
    lat = [lin.state_names.index(s) for s in ("v", "p", "r", "phi")]
    assert np.abs(lin.A[np.ix_(lon, lat)]).max() < 1e-12
    assert np.abs(lin.A[np.ix_(lat, lon)]).max() < 1e-12


def test_short_period_matches_the_classical_approximation(level):
    """The airframe test's reference (tests/test_airframe_core.py): alpha' = Z_a alpha + Z_q q,
    q' = M_a alpha + M_q q, wn^2 = Z_a M_q - M_a Z_q, 2 zeta wn = -(Z_a + M_q). It neglects the
    coupling with speed and flight path, of relative order (w_phugoid / w_sp)^2 = 2.4e-5:
    tolerance 1e-4 on wn and zeta."""
    trim_result, lin = level
    found = {m.name: m for m in modes(lin)}
    rho, a0, T = trim_result.density, trim_result.alpha, trim_result.controls["thrust"]
    wn, zeta = short_period_approximation(AC, rho, V, a0, T)
    sp = found["short period"]
    assert (found["phugoid"].natural_frequency / wn) ** 2 < 1e-4  # the neglected order, checked
    assert sp.natural_frequency == pytest.approx(wn, rel=1e-4)  # 14.42 rad/s
    assert sp.damping_ratio == pytest.approx(zeta, rel=1e-4)  # 0.617


def test_lateral_modes_match_the_analytic_matrix_and_the_dutch_roll_approximation(level):
    """Reference 1 (exact): the eigenvalues of the hand-linearised lateral matrix of the previous
    test, states (v, p, r, phi); A's lateral modes must equal them (tolerance 1e-7 relative: the
    entries agree to 1e-8 and these eigenvalues are well conditioned, distinct and far apart).
    Reference 2 (classical 2-DOF Dutch-roll approximation, beta and r only):
    wn^2 = N_beta + Y_beta N_r / V. It neglects the roll coupling (L_beta, Ixz, N_p); for its
    frequency the textbooks (Etkin & Reid, sec. 6.9) quote agreement within a few percent, its
    damping is notoriously poor and is not compared. Tolerance 5 % on wn (2.1 % here)."""
    trim_result, lin = level
    found = {m.name: m for m in modes(lin)}
    lat = [lin.state_names.index(s) for s in ("v", "p", "r", "phi")]
    exact = np.linalg.eigvals(lin.A[np.ix_(lat, lat)])
    for name in ("Dutch roll", "roll subsidence", "spiral"):
        lam = found[name].eigenvalue
        assert np.min(np.abs(exact - lam)) < 1e-7 * abs(lam), name
        assert found[name].longitudinal_fraction < 1e-6
    qs = 0.5 * trim_result.density * V * V * AC.wing_area
    y_beta = qs * AC.CY_beta / AC.mass
    n_beta = qs * AC.wing_span * AC.Cn_beta / AC.Izz
    n_r = trim_result.density * V * AC.wing_area * AC.wing_span ** 2 * AC.Cn_r / (4 * AC.Izz)
    wn_dutch_roll = math.sqrt(n_beta + y_beta * n_r / V)
    assert found["Dutch roll"].natural_frequency == pytest.approx(wn_dutch_roll, rel=0.05)
    assert found["roll subsidence"].eigenvalue.real < -1.0 < found["spiral"].eigenvalue.real < 0.0
    assert found["phugoid"].longitudinal_fraction > 1 - 1e-6
    assert found["short period"].longitudinal_fraction > 1 - 1e-6


@pytest.fixture(scope="module")
def doublets():
    """The nonlinear co-simulation (master, monolithic; actuators + environment + airframe, still
    air) from the trim with a 0.5 deg and a 1 deg elevator doublet (0.5 s each way from t = 1 s)."""
    runs = {}
    for amplitude in (0.5, 1.0):
        sc = scenario.from_dict({
            "duration": 10.0, "initial_condition": "trim", "turbulence": {"level": "none"},
            "trim": {"airspeed": V, "altitude": H},
            "commands": {"elevator_deg": {"type": "doublet", "start": 1.0, "width": 0.5,
                                          "amplitude": amplitude}}})
        system = sc.system.restricted_to({"Actuators", "Environment", "Airframe"})
        runs[amplitude] = (sc, simulate(
            system, None, duration=sc.duration, commands=sc.commands, parameters=sc.parameters,
            record={"Airframe": ["alpha", "q", "theta"], "Actuators": ["elevator"]}, mode="monolithic"))
    return runs


def test_linear_response_to_an_elevator_doublet_matches_the_nonlinear_cosimulation(level, doublets):
    """lsim on (A, B, C, D) driven by the elevator position the airframe saw (Gauss-Seidel: over
    [t_k, t_k+1] the Actuators output at t_k+1, held: interp=False), against the master's alpha,
    q, theta. What differs is the nonlinearity, second order in the amplitude: the mismatch relative
    to the response is 1.6e-4 at 0.5 deg (tolerance 1e-3) and must grow in proportion to the
    amplitude: the absolute mismatch x4 (3.5 .. 4.5) when the amplitude doubles, which tells a
    second-order effect from an error of the linear model (that would scale x2)."""
    trim_result = level[0]
    lin = linearize(trim_result, outputs=("alpha", "q", "theta"))
    mismatch = {}
    for amplitude, (sc, run) in doublets.items():
        assert run.stop_reason == "completed"
        u = np.zeros((len(run.time), 6))
        position = run.signals["Actuators.elevator"] - trim_result.controls["elevator"]
        u[:-1, 1] = position[1:]
        _, y, _ = lsim((lin.A, lin.B, lin.C, lin.D), u, run.time, interp=False)
        for i, name in enumerate(lin.output_names):
            response = run.signals[f"Airframe.{name}"] - lin.y0[i]
            error = np.abs(response - y[:, i]).max()
            mismatch[amplitude, name] = error
            if amplitude == 0.5:
                assert error < 1e-3 * np.abs(response).max(), name
    for name in lin.output_names:
        assert 3.5 < mismatch[1.0, name] / mismatch[0.5, name] < 4.5, name


def test_actuator_augmented_model_equals_the_actuator_fmu(level, doublets):
    """with_actuators: the channel's linear part is the same transfer function the Actuators core
    advances by its exact ZOH map (fmus/actuators/core.py), so lsim (ZOH, interp=False) of the
    commands reproduces the recorded elevator position to round-off: 1e-12 of the travel. The rate
    limit (80 deg/s) is not reached by a 1 deg doublet (peak rate ~ 40 deg/s), so the linear model
    is valid."""
    trim_result, lin = level
    aug = with_actuators(lin)
    assert aug.A.shape == (30, 30) and aug.B.shape == (30, 6) and aug.input_names[1] == "elevator_cmd"
    k = aug.state_names.index("elevator_position")
    for sc, run in doublets.values():
        u = np.zeros((len(run.time), 6))
        u[:, 1] = [sc.commands["elevator"](t) - trim_result.controls["elevator"] for t in run.time]
        _, _, x = lsim((aug.A, aug.B, aug.C, aug.D), u, run.time, interp=False)
        position = run.signals["Actuators.elevator"] - trim_result.controls["elevator"]
        assert np.abs(x[:, k] - position).max() < 1e-12 * np.abs(position).max() + 1e-15
    # The airframe block is unchanged: the augmented model's airframe eigenvalues are A's.
    airframe_modes = {round(m.eigenvalue.real, 9) for m in modes(lin)}
    augmented_modes = {round(m.eigenvalue.real, 9) for m in modes(aug)}
    assert airframe_modes == augmented_modes


def test_cli_linearize_writes_npz_mat_and_modes(level, tmp_path, capsys):
    _, lin = level
    out = tmp_path / "lin"
    assert main(["linearize", "--airspeed", str(V), "--altitude", str(H), "--out", str(out)]) == 0
    assert "short period" in capsys.readouterr().out
    npz = np.load(out / "linear_model.npz")
    assert np.array_equal(npz["A"], lin.A) and np.array_equal(npz["B"], lin.B)
    assert list(npz["state_names"]) == list(lin.state_names)
    mat = loadmat(out / "linear_model.mat")
    assert np.array_equal(mat["A"], lin.A) and np.array_equal(mat["D"], lin.D)
    rows = json.loads((out / "modes.json").read_text())
    assert {r["name"] for r in rows} >= {"short period", "phugoid", "Dutch roll", "roll subsidence", "spiral"}
    assert (out / "modes.csv").read_text().startswith("name,real,imag")
    assert json.loads((out / "trim.json").read_text())["alpha_rad"] == level[0].alpha
    assert main(["linearize", "--airspeed", str(V), "--altitude", str(H), "--out", str(out / "act"),
                 "--actuators", "--sensors"]) == 0
    augmented = np.load(out / "act" / "linear_model.npz")
    assert augmented["A"].shape == (45, 45)  # 12 airframe + 18 actuator + 15 sensor states
    assert "angular_rate_y_measured" in list(augmented["output_names"])


def test_python_control_state_space_where_installed(level):
    control = pytest.importorskip("control")  # optional package, not a dependency
    _, lin = level
    sys = lin.to_control()
    assert isinstance(sys, control.StateSpace)
    assert np.allclose(np.sort_complex(sys.poles()), np.sort_complex(np.linalg.eigvals(lin.A)))


def test_sensor_augmented_model_has_the_imu_transfer_functions(level):
    """with_sensors appends eq 87 (accelerometer wn^2 / (s^2 + 2 zeta wn s + wn^2), wn 100 rad/s,
    zeta 0.7), eq 89 (gyroscope 1 / (tau_d s + 1), tau_d 10 ms) and the 2 ms delay as a Pade
    (1 - T s/2) / (1 + T s/2). Reference: at any frequency, measured / true output = that product,
    evaluated here from the document's formulas (tolerance 1e-9: both sides are double-precision
    evaluations of well-conditioned complex quotients)."""
    from f16sim.orchestrator.analysis.linearize import with_sensors

    _, lin = level
    aug = with_sensors(with_actuators(lin))
    assert aug.A.shape == (12 + 18 + 3 * 3 + 3 * 2, 12 + 18 + 3 * 3 + 3 * 2)  # airframe, actuators, accel (2nd order + Pade), gyro (1st + Pade)
    T, wn, zeta, tau = 0.002, 100.0, 0.7, 0.01

    def response(w):
        return aug.C @ np.linalg.solve(1j * w * np.eye(aug.A.shape[0]) - aug.A, aug.B) + aug.D

    for w in (0.5, 5.0, 50.0):
        G = response(w)
        pade = (1 - 0.5j * w * T) / (1 + 0.5j * w * T)
        for true, measured, column, H in (
                ("q", "angular_rate_y_measured", 1, 1 / (1j * w * tau + 1)),
                ("p", "angular_rate_x_measured", 0, 1 / (1j * w * tau + 1)),
                ("specific_force_z", "specific_force_z_measured", 1,
                 wn ** 2 / (wn ** 2 - w * w + 2j * zeta * wn * w)),
                ("specific_force_y", "specific_force_y_measured", 2,
                 wn ** 2 / (wn ** 2 - w * w + 2j * zeta * wn * w))):
            ratio = G[aug.output_names.index(measured), column] / G[aug.output_names.index(true), column]
            assert abs(ratio - H * pade) < 1e-9 * abs(H), (true, w)
    # At rest the measured outputs equal the true ones (DC gain 1): y0 carries over.
    assert aug.y0[aug.output_names.index("angular_rate_y_measured")] == lin.y0[lin.output_names.index("q")]
