"""IMU physics: accelerometer and gyroscope triads, document section 10 (eqs 80-89, SPEC "Sensors").

Every one of the six axes runs the document's five-stage chain (eq 80; eq 86 accelerometer, eq 88
gyroscope), one implementation for both sensors:

    y(t) = K H{u(t - T)} + b(t - T) + n(t - T)

1. dynamic filter H(s): accelerometer wn^2 / (s^2 + 2 zeta wn s + wn^2)  (eq 87),
                        gyroscope      1 / (tau_d s + 1)                  (eq 89);
2. scale factor K: drawn once per run, uniform in [1 - tol, 1 + tol], or set explicitly;
3. bias b: first-order Gauss-Markov, b' = -b/tau + w, stationary variance sigma_b^2 (eqs 82-84);
4. white noise n (eq 85) of two-sided power spectral density N^2 (N = noise density);
5. pure delay T (eq 81: the delay applies to the complete processed signal).

Sampled-data form (what the code computes). Step k covers [t_k, t_k + h] with the true input u_k
held, as a co-simulation master holds it; h must stay constant.

- Filter, every step, exact zero-order hold (fmus/common/lti.py):
      x[k+1] = Ad x[k] + Bd u_k,   z[k+1] = C x[k+1] + D u_k   (z = H{u} at t_{k+1}, exactly).
- Sampling: the sensor samples at t_m = m Ts, where Ts is the output sample period (a whole number
  of steps; by default one step, Ts = h). At each sample instant
      b_m = phi b_(m-1) + sigma_b sqrt(1 - phi^2) w_m,   phi = exp(-Ts/tau)   (exact discretisation
                                                           of eq 82: b stays N(0, sigma_b^2))
      n_m = sqrt(N^2 / Ts) v_m                            (white noise of PSD N^2 sampled at Ts)
      s_m = K z + b_m + n_m                               (w_m, v_m independent N(0, 1))
  and s_m is held until the next sample (sample and hold: a real IMU delivers at a set rate).
- Delay: the output at t_k is the held sample of t_k - T (T a whole number of steps, so the delay
  is exact and never interpolates, which would filter the noise): a ring of the last T/h + 1
  samples in the axis itself, the whole-sample case of fmus/common/delay.py, whose push would be a
  Python call between two compiled modules.
- At t = 0 the axis is at rest at its initial input: s_0 = K H(0) u_0 + b_0 with b_0 drawn from the
  stationary N(0, sigma_b^2); before t = 0 the sensor shows s_0 (the delay ring's history). The first
  noise sample enters at t_1 (the noise's scale needs Ts, known at the first step).

Randomness: axis i (accelerometer x, y, z = 0, 1, 2; gyroscope x, y, z = 3, 4, 5) draws from its own
stream numpy Generator(PCG64(SeedSequence(seed, spawn_key=(i,)))), in a fixed order: one uniform for K
(drawn even when K is set explicitly, so the noise does not change with that switch), one normal for
b_0, then the pairs (w_m, v_m), m = 1, 2, ..., drawn `block_size` pairs at a time. A block is a
row-major (block_size, 2) array, so the pairs come off the stream in the same order whatever the block
size, and the bias recursion is continued across blocks with its exact state: the same seed gives
bit-identical output for every block size.

Units: SI. Accelerometer input and output m/s^2 (specific force), gyroscope rad/s (body rates).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from operator import mul

import numpy as np
from numpy.random import PCG64, Generator, SeedSequence

from ..common.errors import InputError, ParameterError, check_finite
from ..common.parameters import check_declared, declared, parameter, required
from ..common.lti import zoh

AXES = ("x", "y", "z")
DEFAULT_SEED = 10
DEFAULT_BLOCK_SIZE = 4096  # noise pairs drawn per block and axis
MAX_SEED = 2**31 - 1  # FMI Integer
# Masters that compute each step as a difference of communication points (fmpy's simulate_fmu)
# jitter the step by a few ulps; such a step counts as the first one (its exact maps are kept).
STEP_JITTER = 1e-9  # relative

# Section 10.3 gives no delay T. 2 ms = two samples of a 1 kHz IMU (one of internal processing, one
# of transfer to the flight computer), a typical tactical-grade MEMS latency and a whole multiple of
# the suite's 1 ms step. An assumption, documented as such (README, deviations).
DEFAULT_DELAY = 0.002  # s

# Noise densities of section 10.3 (the document prints them as "noise variance ... /sqrt(Hz)"; SPEC
# reads them as noise densities N). The model takes N^2, the two-sided PSD, whose unit has integer
# exponents (m^2/s^3, rad^2/s), as FMI unit definitions require.
ACCEL_NOISE_DENSITY = 0.001  # m/s^2/sqrt(Hz)
GYRO_NOISE_DENSITY = 1e-4  # rad/s/sqrt(Hz)
PSD_UNITS = {"m/s2": "m2/s3", "rad/s": "rad2/s"}  # (m/s^2)^2/Hz, (rad/s)^2/Hz


@dataclass(frozen=True)
class SensorParameters:
    """One sensor family's error chain (eq 80). Build it with `accelerometer()` or `gyroscope()`.

    Field names are the suffixes of the FMU parameters (`accel_bias_sigma`, ...), so error messages
    name the variable a user sets.
    """

    name: str  # "accel" or "gyro": prefix of the FMU parameter names
    quantity: str  # measured quantity, prefix of the FMU input names: "specific_force", "angular_rate"
    unit: str  # unit of the measured quantity: "m/s2" or "rad/s"
    numerator: tuple[float, ...]  # H(s) numerator, descending powers of s (eqs 87, 89)
    denominator: tuple[float, ...]  # H(s) denominator, descending powers of s
    # The Sensors FMU parameters <name>_<field>: unit, description, allowed range.
    scale_factor_tolerance: float = required(  # K must stay positive
        "1", "{name}: half-width of the uniform scale-factor draw, K in [1 - tol, 1 + tol] "
        "(section {section})", low=0.0, high=1.0, high_open=True)
    bias_time_constant: float = required(  # inf: a constant turn-on bias
        "s", "{name}: bias correlation time tau of the Gauss-Markov bias (eq 82, section {section})",
        low=0.0, low_open=True)
    bias_sigma: float = required(
        "{unit}", "{name}: stationary bias standard deviation sigma_b (eq 84, section {section})",
        low=0.0, high_open=True)
    noise_psd: float = required(  # unit^2 s = unit^2/Hz
        "{psd_unit}", "{name}: two-sided power spectral density N^2 of the white noise (eq 85); "
        "N = {noise_density:g} {unit}/sqrt(Hz), the noise density of section {section}, squared "
        "(FMI units cannot hold 1/sqrt(Hz)); per-sample std sqrt(N^2/Ts)", low=0.0, high_open=True)
    delay: float = required(  # a whole number of steps
        "s", "{name}: pure time delay T (eq {output_equation}), a whole multiple of the step (not "
        "given by the document: assumed)", low=0.0, high_open=True)

    @property
    def section(self) -> str:
        """The document's section of this sensor."""
        return {"accel": "10.3.1", "gyro": "10.3.2"}[self.name]

    @property
    def output_equation(self) -> int:
        """The document's equation of the measured output (eq 86 accelerometer, 88 gyroscope)."""
        return {"accel": 86, "gyro": 88}[self.name]

    @property
    def noise_density(self) -> float:
        """N = sqrt(PSD), in unit/sqrt(Hz): the Allan deviation's white-noise line at tau = 1 s."""
        return math.sqrt(self.noise_psd)

    @property
    def psd_unit(self) -> str:
        """Unit of noise_psd: (unit)^2/Hz, integer exponents (fmus/common/units.py)."""
        return PSD_UNITS[self.unit]

    def validate(self) -> "SensorParameters":
        """Raise ParameterError naming the first non-physical parameter; return self if all are fine."""
        n = self.name
        check_declared(ParameterError, self, prefix=f"{n}_")
        if (len(self.numerator) > len(self.denominator) or self.denominator[0] == 0.0
                or self.denominator[-1] == 0.0):
            raise ParameterError(f"{n}: H(s) = {self.numerator}/{self.denominator} must be proper "
                                 "with no pole at s = 0")
        return self


@dataclass(frozen=True)
class AccelerometerFilter:
    """The accelerometer's dynamics H(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2) (eq 87); the fields are
    the Sensors FMU parameters accel_<field>, section 10.3.1 defaults."""

    wn: float = parameter(100.0, "rad/s", "accelerometer natural frequency wn (eq 87, section "
                          "10.3.1)", low=0.0, low_open=True, high_open=True)
    zeta: float = parameter(0.7, "1", "accelerometer damping ratio zeta (eq 87, section 10.3.1)",
                            low=0.0, low_open=True, high_open=True)

    def validate(self) -> "AccelerometerFilter":
        check_declared(ParameterError, self, prefix="accel_")
        return self

    def transfer_function(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(numerator, denominator) of H(s), descending powers of s."""
        w2 = self.wn * self.wn
        return (w2,), (1.0, 2.0 * self.zeta * self.wn, w2)


@dataclass(frozen=True)
class GyroscopeFilter:
    """The gyroscope's dynamics H(s) = 1 / (tau_d s + 1) (eq 89); the field is the Sensors FMU
    parameter gyro_time_constant, section 10.3.2 default."""

    time_constant: float = parameter(0.01, "s", "gyroscope dynamics time constant tau_gyro,d (eq 89, "
                                     "section 10.3.2)", low=0.0, low_open=True, high_open=True)

    def validate(self) -> "GyroscopeFilter":
        check_declared(ParameterError, self, prefix="gyro_")
        return self

    def transfer_function(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(numerator, denominator) of H(s), descending powers of s."""
        return (1.0,), (self.time_constant, 1.0)


@dataclass(frozen=True)
class ExplicitScaleFactors:
    """One sensor's scale factors K per body axis when they are set rather than drawn: the Sensors
    FMU parameters <sensor>_scale_factor_<axis> ({name} in a description is the sensor's name)."""

    x: float = parameter(1.0, "1", "{name}: scale factor K of axis x, used when "
                         "use_explicit_scale_factor is true", low=0.0, low_open=True, high_open=True)
    y: float = parameter(1.0, "1", "{name}: scale factor K of axis y, used when "
                         "use_explicit_scale_factor is true", low=0.0, low_open=True, high_open=True)
    z: float = parameter(1.0, "1", "{name}: scale factor K of axis z, used when "
                         "use_explicit_scale_factor is true", low=0.0, low_open=True, high_open=True)


@dataclass(frozen=True)
class ImuSettings:
    """The IMU-wide Sensors FMU parameters, under their own names."""

    seed: int = parameter(DEFAULT_SEED, "1", "seed of the random streams (scale factors, biases, "
                          "noise); the same seed gives bit-identical outputs", low=0, high=MAX_SEED)
    use_explicit_scale_factor: bool = parameter(
        False, "1", "false: each axis's scale factor is drawn once per run, uniform in 1 +- "
        "<sensor>_scale_factor_tolerance; true: <sensor>_scale_factor_<axis>")
    output_sample_period: float = parameter(
        0.0, "s", "sample period of the outputs (sample and hold), a whole multiple of the step; 0: "
        "every step", low=0.0, high_open=True)


def accelerometer(wn: float = AccelerometerFilter.wn, zeta: float = AccelerometerFilter.zeta,
                  scale_factor_tolerance: float = 0.005, bias_time_constant: float = 300.0,
                  bias_sigma: float = 0.01,
                  noise_psd: float = ACCEL_NOISE_DENSITY**2,
                  delay: float = DEFAULT_DELAY) -> SensorParameters:
    """Accelerometer chain, section 10.3.1 defaults: H = wn^2/(s^2 + 2 zeta wn s + wn^2) (eq 87).

    wn (rad/s), zeta (-), tolerance (-), tau_b (s), sigma_b (m/s^2), PSD (m^2/s^3), delay (s).
    """
    numerator, denominator = AccelerometerFilter(wn, zeta).validate().transfer_function()
    return SensorParameters("accel", "specific_force", "m/s2", numerator, denominator,
                            scale_factor_tolerance, bias_time_constant, bias_sigma, noise_psd,
                            delay).validate()


def gyroscope(time_constant: float = GyroscopeFilter.time_constant,
              scale_factor_tolerance: float = 0.002, bias_time_constant: float = 300.0,
              bias_sigma: float = 0.001, noise_psd: float = GYRO_NOISE_DENSITY**2,
              delay: float = DEFAULT_DELAY) -> SensorParameters:
    """Gyroscope chain, section 10.3.2 defaults: H = 1/(tau_d s + 1) (eq 89).

    tau_d (s), tolerance (-), tau_b (s), sigma_b (rad/s), PSD (rad^2/s), delay (s).
    """
    numerator, denominator = GyroscopeFilter(time_constant).validate().transfer_function()
    return SensorParameters("gyro", "angular_rate", "rad/s", numerator, denominator,
                            scale_factor_tolerance, bias_time_constant, bias_sigma, noise_psd,
                            delay).validate()


ACCELEROMETER = accelerometer()
GYROSCOPE = gyroscope()


def axis_generator(seed: int, stream: int) -> Generator:
    """The random stream of axis number `stream` (0..5) for the run seed `seed`."""
    declared(ImuSettings, "seed").check(ParameterError, "seed", seed)
    return Generator(PCG64(SeedSequence(int(seed), spawn_key=(stream,))))


def whole_steps(name: str, duration: float, h: float, minimum: int = 0) -> int:
    """duration / h as an integer (>= minimum), or ParameterError naming the parameter."""
    ratio = duration / h
    steps = round(ratio)
    if abs(ratio - steps) > 1e-9 * max(1.0, ratio) or steps < minimum:
        first = "" if minimum > 0 else "0, "
        raise ParameterError(f"{name} = {duration:.6g} s is outside the allowed values "
                             f"{first}{h:.6g}, {2 * h:.6g}, {3 * h:.6g}, ... s "
                             f"(whole multiples of the step h = {h:.6g} s)")
    return steps


class BiasAndNoise:
    """Bias b_m (eqs 82-84, exact discretisation) and noise n_m (eq 85) at the sample instants.

    Generated `block_size` samples at a time from `rng`, continuing from `initial_bias` (b_0).
    """

    def __init__(self, rng: Generator, params: SensorParameters, sample_time: float,
                 initial_bias: float, block_size: int = DEFAULT_BLOCK_SIZE):
        self._rng = rng
        self.block_size = int(block_size)
        if self.block_size < 1:
            raise ValueError(f"block_size must be >= 1, got {block_size}")
        ratio = sample_time / params.bias_time_constant  # 0 for tau = inf: a constant bias
        self.phi = math.exp(-ratio)
        # sqrt(1 - phi^2) by expm1: Ts/tau ~ 3e-6 would lose 6 digits in 1 - exp(-2 Ts/tau).
        self.drive = params.bias_sigma * math.sqrt(-math.expm1(-2.0 * ratio))
        self.noise_std = math.sqrt(params.noise_psd / sample_time)
        self._last_bias = initial_bias

    def next_block(self) -> tuple[list[float], list[float]]:
        """(b_m, n_m) for the next block_size sample instants (the step path's source), as lists:
        the step takes one of each per sample by index (no array is built only to be converted)."""
        unit = self._rng.standard_normal((self.block_size, 2))  # rows (w_m, v_m), stream order
        biases = gauss_markov_recursion(self.phi, self.drive, unit[:, 0].tolist(), self._last_bias)
        self._last_bias = biases[-1]
        return biases, (self.noise_std * unit[:, 1]).tolist()

    def take(self, n_samples: int) -> tuple[np.ndarray, np.ndarray]:
        """(b_m, n_m) for the next n_samples instants, vectorised for long records (the rest of the
        last block is discarded: use either `take` or `next_block` on one instance, not both).

        The same blocks as `next_block`, the recursion run by scipy.signal.lfilter: its direct form
        II transposed computes b_m = (0 w_m - (-phi) b_(m-1)) + drive w_m, i.e. the same two
        products and one sum as `gauss_markov_recursion`, so the samples are bit for bit the step
        path's (tests/test_sensors_core.py). Imported here, not at module load: only long records
        need it, and scipy.signal takes about half a second to import where the FMU starts.
        """
        from scipy.signal import lfilter

        biases, noises = np.empty(n_samples), np.empty(n_samples)
        for start in range(0, n_samples, self.block_size):
            unit = self._rng.standard_normal((self.block_size, 2))
            bias = lfilter([self.drive], [1.0, -self.phi], unit[:, 0], zi=[self.phi * self._last_bias])[0]
            self._last_bias = float(bias[-1])
            stop = min(start + self.block_size, n_samples)
            biases[start:stop] = bias[:stop - start]
            noises[start:stop] = self.noise_std * unit[:stop - start, 1]
        return biases, noises


def gauss_markov_recursion(phi: float, drive: float, unit_draws: list,
                           last_bias: float) -> list[float]:
    """b_m = phi b_(m-1) + drive w_m for the draws w_m in order, from b_0 = last_bias (eq 82,
    exact discretisation: phi = exp(-Ts/tau), drive = sigma_b sqrt(1 - phi^2))."""
    bias = last_bias
    biases = []
    for w in unit_draws:
        bias = phi * bias + drive * w
        biases.append(bias)
    return biases


def controllable_canonical_form(numerator, denominator
                                ) -> tuple[np.ndarray, np.ndarray, tuple[float, ...], float]:
    """(A, B, C, D) of a proper H(s) = numerator/denominator (descending powers of s), x' = A x + B u,
    y = C x + D u, in controllable canonical form: with the denominator made monic,
    s^n + a_1 s^(n-1) + ... + a_n, and the numerator padded to b_0 s^n + ... + b_n,

        A = [[-a_1 ... -a_n], [I_(n-1) 0]],   B = [1, 0, ..., 0]^T,   C = [b_i - b_0 a_i],   D = b_0.

    The realisation scipy.signal.tf2ss returns, by the same operations (tests/test_sensors_core.py
    compares them bit for bit), written out so that the FMU does not import scipy.signal.
    """
    den = [float(c) for c in denominator]
    lead = den[0]
    if lead == 0.0 or len(numerator) > len(den):
        raise ValueError(f"H(s) = {tuple(numerator)}/{tuple(denominator)} is not proper with a "
                         "nonzero leading denominator coefficient")
    a = [c / lead for c in den[1:]]
    b = [c / lead for c in numerator]
    b = [0.0] * (len(den) - len(b)) + b
    n = len(a)
    a_matrix = np.zeros((n, n))
    a_matrix[0, :] = [-c for c in a]
    a_matrix[1:, :-1] = np.eye(n - 1)
    b_matrix = np.zeros((n, 1))
    b_matrix[0, 0] = 1.0
    return a_matrix, b_matrix, tuple(b[i + 1] - b[0] * a[i] for i in range(n)), b[0]


def variable_names(params: SensorParameters, axis: str) -> tuple[str, str, str, str]:
    """The Sensors FMU's variables of one axis: the true input, the measured output, the bias and
    the scale factor contained in it (truth outputs)."""
    return (f"{params.quantity}_{axis}", f"{params.quantity}_{axis}_measured",
            f"{params.name}_bias_{axis}_truth", f"{params.name}_scale_factor_{axis}_truth")


def block_layout(axes: list[tuple[SensorParameters, str]]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The values block of an InertialMeasurementUnit whose axes are `axes` ((params, axis) in
    the IMU's order; common/exchange.py): the inputs, each axis's true input; the outputs, every
    measurement, then every bias contained in one, then every scale factor
    (InertialMeasurementUnit.step_block)."""
    names = [variable_names(p, a) for p, a in axes]
    return (tuple(n[0] for n in names),
            tuple(n[1] for n in names) + tuple(n[2] for n in names) + tuple(n[3] for n in names))


class SensorAxis:
    """One measurement channel (eq 80) of one sensor family, for one body axis.

    params: the sensor's chain; axis: "x", "y" or "z" (names the input and the explicit-K parameter
    in messages); seed, stream: the random stream (see the module docstring); initial_input: true
    input at t = 0 (unit of the sensor), where the filter starts at rest; scale_factor: None to draw
    K, else K itself; sample_period: Ts in s, 0 = every step; block_size: noise pairs per draw.

    `measured` and `bias_truth` (the bias contained in `measured`, b(t - T) held) are the outputs
    after the last step, or at t = 0 before any step; `scale_factor` is the K of this run.
    `input_name`, `measured_name`, `bias_name`, `scale_factor_name`: its Sensors FMU variables.
    Where the module is compiled, the axis is an extension type (core.pxd) with C fields, and the
    IMU calls its step as a C function.
    """

    def __init__(self, params: SensorParameters, axis: str, seed: int, stream: int,
                 initial_input: float = 0.0, scale_factor: float | None = None,
                 sample_period: float = 0.0, block_size: int = DEFAULT_BLOCK_SIZE):
        self.params = params.validate()
        self.axis = axis
        self.input_name, self.measured_name, self.bias_name, self.scale_factor_name = (
            variable_names(params, axis))
        self.sample_period = declared(ImuSettings, "output_sample_period").check(
            ParameterError, "output_sample_period", sample_period)
        self.block_size = block_size
        self._rng = axis_generator(seed, stream)
        drawn = 1.0 + params.scale_factor_tolerance * self._rng.uniform(-1.0, 1.0)
        if scale_factor is not None:
            declared(ExplicitScaleFactors, axis).check(ParameterError,
                                                       f"{params.name}_scale_factor_{axis}", scale_factor)
        self.scale_factor = drawn if scale_factor is None else float(scale_factor)
        initial_bias = params.bias_sigma * self._rng.standard_normal()  # stationary N(0, sigma_b^2)

        a, b, self._c, self._d = controllable_canonical_form(params.numerator, params.denominator)
        self._a, self._b = a, b
        self._order = len(self._c)  # number of filter states
        self._check_input(initial_input)
        self._x = np.linalg.solve(a, -b[:, 0] * initial_input).tolist()  # at rest: x' = 0
        self._sample = self.scale_factor * self._filter_output(initial_input) + initial_bias
        self._sample_bias = initial_bias
        self._initial_bias = initial_bias
        self.measured = self._sample
        self.bias_truth = initial_bias
        self._h = math.nan  # the step size h (s), set by the first step
        self._consumed = False  # the stream is taken by steps or by a zero-input record

    # -- the step path -----------------------------------------------------------------------
    def step(self, true_input: float, h: float) -> None:
        """Advance by h seconds with the true input (unit of the sensor) held over the step."""
        if true_input - true_input != 0.0:  # NaN or +-inf (inf - inf is NaN): the check says which
            self._check_input(true_input)
        if h != self._h:  # the first step, a jittered step or a wrong one
            self._check_step(h)
        u = true_input
        # Dynamic filter (eqs 87, 89), exact ZOH: x[k+1] = Ad x[k] + Bd u_k, z = C x[k+1] + D u_k.
        # Written out for the document's two filters; any other proper H(s) takes the general form.
        x, order = self._x, self._order
        if order == 2:  # accelerometer, eq 87
            (a00, a01), (a10, a11) = self._ad
            b0, b1 = self._bd
            c0, c1 = self._c
            x0, x1 = x
            x0, x1 = a00 * x0 + a01 * x1 + b0 * u, a10 * x0 + a11 * x1 + b1 * u
            self._x = [x0, x1]
            z = c0 * x0 + c1 * x1 + self._d * u
        elif order == 1:  # gyroscope, eq 89
            ((a00,),), (b0,), (c0,) = self._ad, self._bd, self._c
            x0 = a00 * x[0] + b0 * u
            self._x = [x0]
            z = c0 * x0 + self._d * u
        else:
            self._x = x = [sum(map(mul, row, x)) + b_i * u for row, b_i in zip(self._ad, self._bd)]
            z = self._filter_output(u, x)
        # Sample and hold: a new sample s_m = K z + b_m + n_m every `steps_per_sample` steps.
        self._steps_to_sample -= 1
        if self._steps_to_sample == 0:
            self._steps_to_sample = self._steps_per_sample
            if self._next_draw == len(self._biases):  # block used up: draw the next one
                self._biases, self._noises = self._errors.next_block()
                self._next_draw = 0
            bias = self._biases[self._next_draw]
            noise = self._noises[self._next_draw]
            self._next_draw += 1
            self._sample = self.scale_factor * z + bias + noise
            self._sample_bias = bias
        # Pure delay T of the held sample and of the bias it contains (eq 80), T = n h: each ring
        # holds the last n + 1 values, and the slot after the one written now holds the value of
        # n steps ago (the value itself for n = 0).
        head = self._history_head
        self._sample_history[head] = self._sample
        self._bias_history[head] = self._sample_bias
        head += 1
        if head == len(self._sample_history):
            head = 0
        self._history_head = head
        self.measured = self._sample_history[head]
        self.bias_truth = self._bias_history[head]

    def _filter_output(self, u: float, x: list[float] | None = None) -> float:
        """z = C x + D u, the filtered true input H{u} (unit of the sensor)."""
        return sum(map(mul, self._c, self._x if x is None else x)) + self._d * u

    def _check_input(self, value: float) -> None:
        check_finite(InputError, self.input_name, value, f"any finite value in {self.params.unit}")

    def _check_step(self, h: float) -> None:
        """The first step fixes h; a later step must have the same h up to rounding jitter."""
        if math.isnan(self._h):
            self._start(h)
        elif abs(h - self._h) > STEP_JITTER * self._h:
            raise InputError(f"step size = {h:.9g} s differs from the first step {self._h:.9g} s; "
                             f"allowed: {self._h:.9g} s (the sensors' delay line and sample clock "
                             "need a constant step)")

    def _start(self, h: float) -> None:
        """First step: fix h, build the ZOH map, the sample clock, the noise source, the delays."""
        if not (math.isfinite(h) and h > 0.0):
            raise InputError(f"step size = {h} s is outside the allowed range (0, inf) s")
        delay_steps = whole_steps(f"{self.params.name}_delay", self.params.delay, h)
        self._steps_per_sample = (whole_steps("output_sample_period", self.sample_period, h, 1)
                                  if self.sample_period > 0.0 else 1)
        ad, bd = zoh(self._a, self._b, h)
        self._ad = tuple(map(tuple, ad.tolist()))
        self._bd = tuple(bd[:, 0].tolist())
        self._errors = self._error_source(self.sample_period if self.sample_period > 0.0 else h)
        # b_m and n_m of the current block, the next one at _next_draw; the first step draws a block.
        self._biases, self._noises, self._next_draw = [], [], 0
        self._steps_to_sample = self._steps_per_sample
        # The delay rings (step): before t = 0 the sensor showed s_0 and its bias.
        self._sample_history = [self._sample] * (delay_steps + 1)
        self._bias_history = [self._sample_bias] * (delay_steps + 1)
        self._history_head = 0
        self._h = h

    def _error_source(self, sample_time: float) -> BiasAndNoise:
        if self._consumed:
            raise RuntimeError("this axis's random stream is already in use")
        self._consumed = True
        return BiasAndNoise(self._rng, self.params, sample_time, self._initial_bias, self.block_size)

    # -- the record path -----------------------------------------------------------------------
    def zero_input_record(self, n_samples: int, sample_time: float) -> tuple[np.ndarray, np.ndarray]:
        """The samples s_m and biases b_m, m = 1..n_samples, at instants Ts = sample_time apart, for a
        true input held at zero from t = 0: vectorised, for long statistical records.

        Bit for bit the samples that the step path takes (before its delay and hold) on a fresh axis
        built with initial_input = 0 and the same seed, stream and block size, stepped with u = 0 and
        Ts = the sample period (or the step): the filter state is then exactly 0 at every step, so
        the step path's K z + b_m + n_m is (K 0 + b_m) + n_m = b_m + n_m in floating point, and both
        paths take b_m, n_m from the same BiasAndNoise blocks. Only on an axis never stepped.
        """
        if self._x != [0.0] * len(self._x) or not math.isnan(self._h):
            raise RuntimeError("zero_input_record needs a fresh axis built with initial_input = 0")
        bias, noise = self._error_source(sample_time).take(n_samples)
        return np.add(bias, noise, out=noise), bias  # s_m = b_m + n_m, in place (long records)


class InertialMeasurementUnit:
    """Accelerometer and gyroscope triads (section 10.3): six SensorAxis, body axes x, y, z.

    Inputs per step: true specific force f_b (m/s^2, 3) and true body rates p, q, r (rad/s, 3).
    `scale_factors`: None (drawn) or six explicit values (accelerometer x, y, z, gyroscope x, y, z).
    """

    def __init__(self, accel: SensorParameters = ACCELEROMETER, gyro: SensorParameters = GYROSCOPE,
                 seed: int = DEFAULT_SEED, initial_specific_force=(0.0, 0.0, 0.0),
                 initial_angular_rate=(0.0, 0.0, 0.0), scale_factors=None,
                 sample_period: float = 0.0, block_size: int = DEFAULT_BLOCK_SIZE):
        explicit = [None] * 6 if scale_factors is None else list(scale_factors)
        initial = [*initial_specific_force, *initial_angular_rate]
        if len(explicit) != 6 or len(initial) != 6:
            raise ValueError("six scale factors and six initial inputs are needed")
        families = [accel] * 3 + [gyro] * 3
        self.axes = tuple(
            SensorAxis(p, AXES[i % 3], seed, i, initial[i], explicit[i], sample_period, block_size)
            for i, p in enumerate(families))

    def step(self, specific_force, angular_rate, h: float) -> None:
        """Advance every axis by h seconds with the true inputs held over the step."""
        for axis, value in zip(self.axes, (*specific_force, *angular_rate), strict=True):
            axis.step(value, h)

    def step_block(self, values, h: float) -> None:
        """One FMI step: advance every axis by h seconds with its true input read from the values
        block, then write the measurements, biases and scale factors into it (`block_layout`;
        common/exchange.py)."""
        axis: SensorAxis
        for k in range(len(self.axes)):
            axis = self.axes[k]
            axis.step(values[k], h)
        self.write_block(values)

    def write_block(self, values) -> None:
        """Write every axis's measurement, the bias it contains and its scale factor into their
        slots of the values block (`block_layout`)."""
        axis: SensorAxis
        n = len(self.axes)
        for k in range(n):
            axis = self.axes[k]
            values[n + k] = axis.measured
            values[2 * n + k] = axis.bias_truth
            values[3 * n + k] = axis.scale_factor

    @property
    def measured(self) -> list[float]:
        """Measured specific force (m/s^2, x y z) then measured body rates (rad/s, x y z)."""
        return [a.measured for a in self.axes]

    @property
    def bias_truth(self) -> list[float]:
        """The bias contained in each measurement (same order and units as `measured`)."""
        return [a.bias_truth for a in self.axes]

    @property
    def scale_factors(self) -> list[float]:
        """The scale factor K of each axis for this run (-)."""
        return [a.scale_factor for a in self.axes]


def block_view(values):
    """`values`, a values block, as this module's step_block takes it fastest
    (common/exchange.py: made once per instance)."""
    return values
