"""Typed signatures of smc._core (the compiled part of the smc package), for IDEs and type
checkers. tests/python/test_stubs.py checks that every public name of the module is here and
every name here is in the module. Units are in every name: _rad, _rad_s, _nm, _s, _hz."""

from os import PathLike
from typing import Any, Callable, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]
BoolArray = npt.NDArray[np.bool_]
GainValue = Union[float, Sequence[float], Array]

# ------------------------------------------------------------------ errors

class InputError(ValueError):
    """Bad input from a file or an argument: str(e) is '<source>:<line>: <field>: <reason>'."""

    source: str
    line: int  # 1-based, 0 when unknown
    field: str

class GainError(ValueError):
    """A gain that violates its constraint (SPEC §4)."""

    gain: str

class StoppedError(RuntimeError):
    """The deployment failed after torque went on; the servos were told to switch off first."""

    shutdown: str  # what the servos acknowledged
    log: Optional[ServoLog]  # the log up to the error

# ------------------------------------------------------------------ robots

class Robot:
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def content_hash(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def home_rad(self) -> Array: ...
    @property
    def lower_rad(self) -> Array: ...
    @property
    def upper_rad(self) -> Array: ...
    @property
    def effort_limit_nm(self) -> Array: ...
    @property
    def servo_models(self) -> list[str]: ...
    @property
    def bus_ids(self) -> list[int]: ...
    @property
    def payload_mass_kg(self) -> float: ...
    @property
    def stiffness_nm_per_rad(self) -> Array: ...
    def mass_matrix_kg_m2(self, q_rad: ArrayLike) -> Array:
        """M(q) [kg·m²] (n × n), the payload included."""
    def bias_torque_nm(self, q_rad: ArrayLike, qd_rad_s: ArrayLike) -> Array:
        """h(q, q̇) = C(q, q̇) q̇ + G(q) [N·m]."""
    def gravity_torque_nm(self, q_rad: ArrayLike) -> Array:
        """G(q) [N·m]."""
    def coriolis_torque_nm(self, q_rad: ArrayLike, qd_rad_s: ArrayLike) -> Array: ...
    def inverse_dynamics_nm(
        self, q_rad: ArrayLike, qd_rad_s: ArrayLike, qdd_rad_s2: ArrayLike
    ) -> Array: ...
    def forward_dynamics_rad_s2(
        self, q_rad: ArrayLike, qd_rad_s: ArrayLike, tau_nm: ArrayLike
    ) -> Array: ...
    def kinetic_energy_j(self, q_rad: ArrayLike, qd_rad_s: ArrayLike) -> float: ...
    def potential_energy_j(self, q_rad: ArrayLike) -> float: ...

def preset_names() -> list[str]: ...
def load_robot(
    name_or_path: str,
    *,
    kp: Optional[int] = None,
    vin_v: Optional[float] = None,
    payload_scale: Optional[float] = None,
    firmware_rate_hz: Optional[float] = None,
) -> Robot:
    """A preset (pendulum1, planar2, cool3, arm6) or a robot YAML file."""

class Trajectory:
    @property
    def dof(self) -> int: ...
    @property
    def duration_s(self) -> float: ...
    def sample(self, t_s: float) -> tuple[Array, Array, Array]:
        """(position_rad, velocity_rad_s, acceleration_rad_s2) at t_s."""
    def samples(self, dt_s: float = 0.002) -> dict[str, Array]: ...

def excitation(
    robot: Robot,
    kind: str = "multisine",
    *,
    amplitude_rad: float = 0.4,
    frequencies_hz: Sequence[float] = (0.25, 0.6, 1.3),
    duration_s: float = 10.0,
    chirp_start_hz: float = 0.1,
    chirp_end_hz: float = 3.0,
    hold_s: float = 1.0,
    move_joints: Sequence[str] = (),
) -> Trajectory:
    """multisine, chirp, steps or quintic around home, as `smc simulate --trajectory`."""

def trajectory_from_samples(time_s: ArrayLike, position_rad: ArrayLike) -> Trajectory: ...
def load_trajectory_csv(path: str, robot: Robot) -> Trajectory: ...

class ServoLog:
    @property
    def joint_names(self) -> list[str]: ...
    metadata: dict[str, str]
    @property
    def time_s(self) -> Array: ...
    @property
    def goal_rad(self) -> Array: ...
    @property
    def position_rad(self) -> Array: ...
    @property
    def velocity_rad_s(self) -> Array: ...
    @property
    def duty(self) -> Array: ...
    @property
    def supply_voltage_v(self) -> Array: ...
    @property
    def torque_enable(self) -> Array: ...
    def __len__(self) -> int: ...
    def to_csv(self) -> str: ...
    def write_csv(self, path: str) -> None: ...
    def resample(self, period_s: float) -> ServoLog: ...
    @staticmethod
    def from_arrays(
        time_s: ArrayLike,
        joint_names: Sequence[str],
        goal_rad: ArrayLike,
        position_rad: ArrayLike,
        *,
        velocity_rad_s: Optional[ArrayLike] = None,
        duty: Optional[ArrayLike] = None,
        supply_voltage_v: Optional[ArrayLike] = None,
        torque_enable: Optional[ArrayLike] = None,
        metadata: dict[str, str] = {},
    ) -> ServoLog: ...

def read_log(path: str) -> ServoLog:
    """A SPEC §7 CSV log or a shared XL330 JSON log, validated."""

# ------------------------------------------------------------------ plant

class PlantOptions:
    substeps_per_tick: int
    bus_latency_s: float
    position_noise_rad: float
    velocity_noise_rad_s: float
    seed: int
    integrator: str  # "heun" | "euler"
    quantize: bool
    friction_enabled: bool
    servos_enabled: bool
    end_stops: bool
    encoder_noise_in_firmware: bool
    encoder_offset_rad: list[float]
    def __init__(
        self,
        *,
        substeps_per_tick: int = 1,
        bus_latency_s: float = 0.002,
        position_noise_rad: float = 0.0,
        velocity_noise_rad_s: float = 0.0,
        seed: int = 1,
        integrator: str = "heun",
        quantize: bool = True,
        friction_enabled: bool = True,
        servos_enabled: bool = True,
        end_stops: bool = False,
        encoder_noise_in_firmware: bool = False,
    ) -> None: ...

class Plant:
    def __init__(self, robot: Robot, options: PlantOptions = ...) -> None: ...
    @property
    def dof(self) -> int: ...
    @property
    def physics_step_s(self) -> float: ...
    @property
    def firmware_rate_hz(self) -> float: ...
    def reset(self, q0_rad: ArrayLike, qd0_rad_s: Optional[ArrayLike] = None) -> None: ...
    def set_goal_positions(self, goal_rad: ArrayLike) -> None: ...
    def set_torque_enabled(self, joint: int, enabled: bool) -> None: ...
    def set_external_torque(self, torque_nm: ArrayLike) -> None: ...
    def step(self) -> None: ...
    def advance_to(self, time_s: float) -> None: ...
    def measurement(self) -> dict[str, Any]:
        """sample_time_s, position_rad, velocity_rad_s, duty (what the host reads)."""
    @property
    def time_s(self) -> float: ...
    @property
    def position_rad(self) -> Array: ...
    @property
    def velocity_rad_s(self) -> Array: ...
    @property
    def goal_rad(self) -> Array: ...
    @property
    def duty(self) -> Array: ...
    @property
    def motor_torque_nm(self) -> Array: ...
    @property
    def friction_torque_nm(self) -> Array: ...

def simulate(
    robot: Robot,
    trajectory: Trajectory,
    *,
    options: PlantOptions = ...,
    sample_period_s: float = 0.005,
    torque_off_s: Sequence[Union[tuple[float, float], tuple[float, float, Sequence[str]]]] = (),
    torque_on_blend_s: float = 0.0,
) -> tuple[ServoLog, dict[str, Any]]:
    """`smc simulate` open loop: (log, summary as --json)."""

# ------------------------------------------------------------------ control

def controller_names() -> list[str]: ...
def gain_info(controller: str) -> list[dict[str, Any]]: ...
def default_gains(controller: str, robot: Robot) -> dict[str, Union[float, Array]]: ...

class ControlInput:
    time_s: float
    q_d: Array
    qd_d: Array
    qdd_d: Array
    q: Array
    qd: Array
    previous_torque_nm: Array
    previous_saturated: Array
    def __init__(self, n: int) -> None: ...

class ControlOutput:
    def __init__(self, n: int) -> None: ...
    @property
    def torque_nm(self) -> Array: ...
    @property
    def expected_acceleration_rad_s2(self) -> Array: ...
    @property
    def goal_rad(self) -> Array: ...
    @property
    def sliding(self) -> Array: ...
    @property
    def switching_gain(self) -> Array: ...

class Controller:
    @property
    def name(self) -> str: ...
    @property
    def outputs_torque(self) -> bool: ...
    @property
    def dof(self) -> int: ...
    @property
    def control_period_s(self) -> float: ...
    @property
    def gains(self) -> dict[str, Union[float, Array]]: ...
    def reset(self, q_rad: ArrayLike, qd_rad_s: ArrayLike) -> None: ...
    def step(self, input: ControlInput, output: ControlOutput) -> None: ...

def make_controller(
    name: str,
    robot: Robot,
    gains: dict[str, GainValue] = {},
    control_period_s: float = 0.002,
) -> Controller: ...
def controller_from_gain_file(gains: GainFile, robot: Robot) -> Controller: ...

class Converter:
    def __init__(
        self,
        robot: Robot,
        kind: str = "dynamic",
        *,
        lookahead_s: Optional[float] = None,
        control_period_s: float = 0.002,
    ) -> None: ...
    @property
    def kind(self) -> str: ...
    @property
    def lookahead_s(self) -> float: ...
    @property
    def stiffness_nm_per_rad(self) -> Array: ...
    @property
    def damping_nm_s_per_rad(self) -> Array: ...
    @property
    def band_rad(self) -> Array: ...
    def convert(
        self,
        torque_nm: ArrayLike,
        q_rad: ArrayLike,
        qd_rad_s: ArrayLike,
        acceleration_rad_s2: ArrayLike,
    ) -> dict[str, Array]:
        """goal_rad, achieved_torque_nm, saturated, at_limit."""

class ControlLoop:
    def __init__(
        self, robot: Robot, controller: Controller, converter: Optional[Converter] = None
    ) -> None: ...
    @staticmethod
    def from_gain_file(gains: GainFile, robot: Robot) -> ControlLoop: ...
    @property
    def controller(self) -> Controller: ...
    @property
    def control_period_s(self) -> float: ...
    def reset(self, q_rad: ArrayLike, qd_rad_s: ArrayLike) -> None: ...
    def step(
        self,
        time_s: float,
        q_d_rad: ArrayLike,
        qd_d_rad_s: ArrayLike,
        qdd_d_rad_s2: ArrayLike,
        position_rad: ArrayLike,
        velocity_rad_s: ArrayLike,
    ) -> str:
        """'ok', 'repaired', 'fault' or 'non-finite-goal'."""
    @property
    def goal_rad(self) -> Array: ...
    @property
    def torque_desired_nm(self) -> Array: ...
    @property
    def torque_achieved_nm(self) -> Array: ...
    @property
    def sliding_rad(self) -> Array: ...
    @property
    def switching_gain_rad_s2(self) -> Array: ...
    @property
    def converter_saturated(self) -> BoolArray: ...
    @property
    def at_limit(self) -> BoolArray: ...
    def fault(self) -> str: ...

class GainFile:
    def __init__(
        self,
        controller: str,
        gains: dict[str, GainValue] = {},
        *,
        control_period_s: float = 0.002,
        joint_names: Sequence[str] = (),
        converter_kind: Optional[str] = None,
        lookahead_s: Optional[float] = None,
        provenance: dict[str, str] = {},
    ) -> None: ...
    @property
    def controller(self) -> str: ...
    @property
    def control_period_s(self) -> float: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def gains(self) -> dict[str, Union[float, Array]]: ...
    @property
    def converter_kind(self) -> Optional[str]: ...
    @property
    def lookahead_s(self) -> Optional[float]: ...
    @property
    def provenance(self) -> dict[str, str]: ...
    @property
    def source(self) -> str: ...
    @property
    def has_checksum(self) -> bool: ...
    def check(self, robot: Robot) -> None: ...
    def check_inputs(self, robot: Robot) -> bool: ...
    def to_yaml(self) -> str: ...
    def write(self, path: str) -> None: ...

def load_gain_file(path: str) -> GainFile: ...
def parse_gain_file(text: str, source: str = "<string>") -> GainFile: ...
def simulate_closed_loop(
    robot: Robot,
    trajectory: Trajectory,
    controller: str = "",
    *,
    gains: Union[GainFile, dict[str, GainValue], None] = None,
    converter: str = "dynamic",
    control_period_s: Optional[float] = None,
    payload_scale: float = 1.5,
    options: PlantOptions = ...,
) -> dict[str, Any]:
    """`smc simulate --controller`: per-period records, joint_names, summary, fault."""

# ------------------------------------------------------------------ identification

class IdentificationFile:
    @property
    def model(self) -> str: ...
    @property
    def joint(self) -> str: ...
    @property
    def parameters(self) -> list[dict[str, Any]]: ...
    def parameter(self, name: str) -> dict[str, Any]: ...
    @property
    def derived(self) -> Optional[dict[str, Any]]: ...
    @property
    def friction_bound(self) -> Optional[dict[str, float]]: ...
    @property
    def prediction_band(self) -> Optional[dict[str, float]]: ...
    @property
    def train_mae_rad(self) -> float: ...
    @property
    def holdout_mae_rad(self) -> float: ...
    @property
    def cv_scheme(self) -> str: ...
    @property
    def cv_mae_rad(self) -> float: ...
    @property
    def cost(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def fit_time_s(self) -> float: ...
    @property
    def covariance_inflation(self) -> float: ...
    @property
    def logs(self) -> list[dict[str, Any]]: ...
    @property
    def logs_hash(self) -> str: ...
    @property
    def tool(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def content_hash(self) -> str: ...
    def to_yaml(self) -> str: ...
    def to_text(self) -> str: ...
    def write(self, path: str) -> None: ...

def read_identification_file(path: str) -> IdentificationFile: ...
def parse_identification_file(text: str, source: str = "<string>") -> IdentificationFile: ...

class IdentifyResult:
    @property
    def file(self) -> IdentificationFile: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def selected_by(self) -> str: ...
    @property
    def candidates(self) -> list[dict[str, Any]]: ...
    def rollout(self, log: LogInput) -> dict[str, Array]:
        """The chosen model's free rollout and 95% band on a log."""

LogInput = Union[str, "PathLike[str]", ServoLog]

def identify(
    logs: Sequence[LogInput],
    *,
    holdout: Sequence[LogInput] = (),
    model: str = "load-dependent",
    joint: str = "pendulum",
    robot: Optional[Robot] = None,
    resample_s: float = 0.005,
    p_divisor: float = 256.0,
    losses: Sequence[str] = ("squares",),
    segments_s: Sequence[float] = (0.0, 1.0),
    coverage: float = 0.99,
    progress: Optional[Callable[[dict[str, Any]], None]] = None,
) -> IdentifyResult:
    """`smc identify` (one joint): cross-validated model choice, held-out scoring."""

class WholeArmResult:
    @property
    def files(self) -> list[IdentificationFile]: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def summary_yaml(self) -> str: ...
    @property
    def text(self) -> str: ...
    @property
    def bootstrap_replicas_csv(self) -> str: ...
    @property
    def traces(self) -> list[dict[str, Any]]: ...

def identify_whole_arm(
    robot: Robot,
    logs: Sequence[LogInput],
    *,
    holdout: Sequence[LogInput] = (),
    resample_s: float = 0.005,
    max_iterations: int = 60,
    fit_payload: bool = True,
    prior_spread: float = 0.0,
    prior_noise_rad: float = 0.0005,
    ticks: Literal["staircase", "goals", "none"] = "staircase",
    reading_noise_rad: float | Literal["fit"] = "fit",
    bootstrap: int = 0,
    deviation_window_s: float = 0.5,
    function_tolerance: float = 1e-06,
    fit_offsets: bool = False,
    simulated_deviations: int = 64,
) -> WholeArmResult:
    """`smc identify --whole-arm`: every servo, the payload and the read delay at once."""

def whole_arm_information(
    robot: Robot,
    logs: Sequence[LogInput],
    *,
    resample_s: float = 0.005,
    fit_payload: bool = True,
) -> dict[str, Any]:
    """How much logs inform the whole-arm fit at the robot's values (predicted deviations)."""

class ExcitationDesign:
    """`smc excite`'s design: the goals, their harmonics and the information they give."""
    @property
    def joints(self) -> list[str]: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def sample_period_s(self) -> float: ...
    @property
    def time_s(self) -> Array: ...
    @property
    def goal_rad(self) -> Array: ...
    @property
    def frequencies_hz(self) -> list[list[float]]: ...
    @property
    def amplitude_rad(self) -> list[float]: ...
    @property
    def peak_velocity_rad_s(self) -> list[float]: ...
    @property
    def simulated_log(self) -> ServoLog: ...
    @property
    def candidate_log_det(self) -> list[float]: ...
    @property
    def candidate_worst_deviation(self) -> list[float]: ...
    @property
    def candidate_uninformed(self) -> list[int]: ...
    @property
    def chosen(self) -> int: ...
    @property
    def predicted_deviation_per_rad(self) -> dict[str, float]: ...
    @property
    def design_values(self) -> dict[str, float]: ...
    @property
    def worst_parameter(self) -> str: ...
    @property
    def coasts(self) -> list[tuple[float, float, list[str]]]: ...
    @property
    def log_det(self) -> float: ...
    @property
    def rank(self) -> int: ...
    @property
    def parameters(self) -> int: ...
    @property
    def condition_number(self) -> float: ...
    def to_csv(self) -> str: ...
    def write(self, path: str) -> None: ...

def design_excitation(
    robot: Robot,
    *,
    duration_s: float = 20.0,
    base_frequency_hz: float = 0.1,
    harmonics: int = 4,
    amplitude_rad: float = 0.6,
    limit_fraction: float = 0.8,
    velocity_fraction: float = 0.8,
    ramp_s: float = 1.0,
    candidates: int = 8,
    seed: int = 1,
    sample_period_s: float = 0.005,
    torque_off_s: Sequence[Union[tuple[float, float], tuple[float, float, Sequence[str]]]] = (),
    coast: Sequence[str] = (),
    coasts: int = 4,
    coast_s: float = 0.5,
    criterion: str = "log-det",
    given: Sequence[LogInput] = (),
    progress: Optional[Callable[[int, int, float], None]] = None,
) -> ExcitationDesign:
    """`smc excite`: a multi-joint goal trajectory for identify_whole_arm (D-optimal, or
    criterion="worst-deviation")."""

# ------------------------------------------------------------------ tuning

def batch_jobs(batch: str) -> list[dict[str, Any]]: ...
def tune(
    batch: str,
    out_dir: str = "tune-out",
    *,
    threads: int = 2,
    job: Optional[str] = None,
    robot: Optional[str] = None,
    progress: Optional[Callable[[dict[str, Any]], None]] = None,
) -> dict[str, Any]:
    """`smc tune`: gain files in out_dir, the --json summary returned."""

# ------------------------------------------------------------------ deployment

class VirtualBus:
    def __init__(
        self,
        robot: Robot,
        *,
        options: PlantOptions = ...,
        drop_reply_probability: float = 0.0,
        corrupt_probability: float = 0.0,
        initial_position_rad: Optional[Sequence[float]] = None,
        seed: int = 1,
        baud: int = 1000000,
    ) -> None: ...
    @property
    def time_s(self) -> float: ...
    @property
    def position_rad(self) -> Array: ...
    def stats(self) -> dict[str, Any]: ...

class Runtime:
    def __init__(
        self,
        gains: GainFile,
        robot: Robot,
        *,
        bus: Optional[VirtualBus] = None,
        port: str = "",
        baud: int = 1000000,
        duration_s: float = 5.0,
        amplitude_rad: float = 0.4,
        frequencies_hz: Sequence[float] = (0.25, 0.6, 1.3),
        trajectory: Optional[Trajectory] = None,
        stream_reference: bool = False,
        on_stop: str = "hold",
        timeout_budget: int = 5,
        watchdog_20ms: int = 25,
        fast_sync_read: bool = False,
    ) -> None: ...
    def start(self) -> None: ...
    def step(self) -> bool: ...
    def finish(self) -> tuple[dict[str, Any], ServoLog]: ...
    def __enter__(self) -> Runtime: ...
    def __exit__(self, *exc: object) -> bool: ...
    def now_s(self) -> float: ...
    @property
    def total_periods(self) -> int: ...
    def push_reference(
        self, q_rad: ArrayLike, qd_rad_s: ArrayLike, qdd_rad_s2: ArrayLike
    ) -> None: ...

def deploy(
    gains: GainFile,
    robot: Robot,
    *,
    bus: Optional[VirtualBus] = None,
    port: str = "",
    reference: Optional[Callable[[float], tuple[ArrayLike, ArrayLike, ArrayLike]]] = None,
    duration_s: float = 5.0,
    amplitude_rad: float = 0.4,
    frequencies_hz: Sequence[float] = (0.25, 0.6, 1.3),
    on_stop: str = "hold",
) -> tuple[dict[str, Any], ServoLog]:
    """`smc deploy`: (summary as --json, log)."""
