"""The scenario: what a user asks of one run (environment, delay, ...), declared once, field by field.

Each field of :class:`Scenario` carries its :class:`~pneu_sim.config.options.Option`: flag, help, docs line,
unit, check, text parser and the node parameters it becomes.  From that one table come the command lines of
``simulate``, ``orchestrate`` and ``host`` (:func:`add_arguments`, :func:`scenario_from_args`), the nodes'
parameter declarations, ``params/teleop.yaml`` and the launch file's arguments
(:mod:`pneu_sim.config.node_params`) and the options table of the docs (``python -m pneu_sim.generate``).
A scenario is checked once, when it is built (``__post_init__``): each field by its option's check, then
what depends on two fields (a press-hold needs an obstacle; re-enables inside the run).
"""
from __future__ import annotations

import argparse
import math
from dataclasses import MISSING, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pneu_msgs_py.parameters import ParamSpec
from pneu_sim.base.errors import ScenarioError
from pneu_sim.config.options import (
    NodeParam,
    choice_of,
    finite_seconds,
    option,
    options,
    parse_integer,
    parse_interval,
    parse_optional_number,
    parse_text,
    parse_times,
    sentinel,
    unsentinel,
)
from pneu_sim.config.registry import ARCHITECTURES, PLANTS
from pneu_sim.model.environment import ENVIRONMENTS
from pneu_sim.model.hand import IntendedMotion, PressAndHold
from pneu_sim.model.rig import (
    MAX_HOSE_M,
    MAX_SUPPLY_PA,
    MIN_SUPPLY_PA,
    ROLES,
    HoseLengths,
    check_hose,
    check_supply,
    side_hose,
)

if TYPE_CHECKING:
    from pneu_sim.config.loader import Model

NS_PER_S = 1_000_000_000
SIDES = ("pneu_master", "pneu_slave")
"""The side nodes."""
CHANNEL = ("pneu_channel",)
ORDER_POLICIES = ("fifo", "latest")
"""The channel's order policies (:mod:`pneu_sim.control.delay`)."""
MOTIONS = ("cycle", "press-hold")
"""The operator's intended motions: ``cycle`` (``hand.yaml``'s cosine push to the obstacle and back,
Eq. 17) or ``press-hold`` (both sides start at rest ``APPROACH_M`` before the obstacle; the hand presses
until ``PRESS_FORCE_N`` would be held and stays there: the slave stays in contact to the end)."""
APPROACH_M = 0.005
"""A press-hold run starts this far before the obstacle, m."""
PRESS_FORCE_N = 3.0
"""The force a press-hold run's hand holds on the obstacle (through its spring in series with it), N."""
RISE_S = 1.0
"""The press-hold hand's half-cosine rise to its target, s."""
MAX_DELAY_S = 10.0
"""The longest one-way delay a scenario may ask for, s."""
MAX_DURATION_S = 3600.0
"""The longest run a scenario may ask for, s."""


def _same(value: Any) -> Any:
    return value


def _field(name: str) -> Any:
    """``of``: the scenario's field ``name``, the same on every side."""
    return lambda sc, _role: getattr(sc, name)


def _side_param(name: str, default: Any, description: str, *, back: Any = _same, of: Any = None,
                per_side: bool = False, **kw: Any) -> NodeParam:
    """A side parameter named ``name`` set from the field of that name (or ``of``) and read back with ``back``."""
    return NodeParam(ParamSpec(name, default, description, **kw), SIDES, of or _field(name), back, per_side)


def _channel_param(name: str, default: Any, description: str, of: Any = None, **kw: Any) -> NodeParam:
    return NodeParam(ParamSpec(name, default, description, **kw), CHANNEL, of or _field(name))


def _sci(x: float) -> str:
    """``1.5e5`` for 150000 (the docs' way of writing a pressure)."""
    mantissa, exponent = f"{x:e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


MAX_NOISE_SCALE = 100.0
"""The largest scale of the rig sensors' noise a scenario may ask for."""


def _noise_scale_check(value: Any) -> str | None:
    if not (isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
            and 0.0 <= value <= MAX_NOISE_SCALE):
        return f"must be in [0, {MAX_NOISE_SCALE:g}], got {value!r}"
    return None


def _delay_check(value: Any) -> str | None:
    return finite_seconds(value) or (f"{value} s is longer than {MAX_DELAY_S:g} s" if value > MAX_DELAY_S else None)


def _loss_check(value: Any) -> str | None:
    if not (isinstance(value, (int, float)) and 0.0 <= value < 1.0):
        return f"must be in [0, 1), got {value!r}"
    return None


def _duration_check(value: Any) -> str | None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and 0.0 < value <= MAX_DURATION_S):
        return f"must be in (0, {MAX_DURATION_S:g}] s, got {value!r}"
    return None


def _seed_check(value: Any) -> str | None:
    return None if isinstance(value, int) and not isinstance(value, bool) and value >= 0 else \
        f"must be an integer >= 0, got {value!r}"


def _order_check(value: Any) -> str | None:
    return None if value in ORDER_POLICIES else f"choose one of {', '.join(ORDER_POLICIES)}"


def _outage_check(value: Any) -> str | None:
    if value is None:
        return None
    start, length = value
    if not (math.isfinite(start) and math.isfinite(length) and start >= 0.0 and length > 0.0):
        return f"START must be >= 0 and LENGTH > 0 s, got {start!r}:{length!r}"
    return None


def _outage_part(i: int) -> Any:
    return lambda sc, _role: 0.0 if sc.outage is None else float(sc.outage[i])


@dataclass(frozen=True)
class Scenario:
    """The user's choices for one run: the declared scenario table (each field's option: its metadata).

    Attributes
    ----------
    environment : str
        ``free``, ``soft`` or ``stiff``.
    delay_s : float
        One-way transmission delay, s.
    jitter_s : float
        Standard deviation of the delay jitter, s.
    loss : float
        Probability of losing a sample, in [0, 1).
    gains : str
        Gain set name in ``params/control.yaml`` (``sim``, ``exp``).
    architecture : str
        The control law, a name of :data:`pneu_sim.config.registry.ARCHITECTURES`.
    duration_s : float
        Length of the run, s.
    seed : int
        Seed of the channel's random draws (and of the rig's sensor noise).
    order : str
        Channel order policy (``fifo`` or ``latest``).
    outage : (float, float), optional
        ``(start_s, length_s)``: the channel drops every sample sent in that
        window, both directions (a cut link).
    enable_at : tuple of float
        Times (s from the start) at which the operator asks the slave to leave
        safe hold (``/slave/enable``).
    plant : str
        The simulated plant, a name of :data:`pneu_sim.config.registry.PLANTS` (``paper``, ``rig``).
    hose_m : float, optional
        Length of both sides' hoses between valves and chambers, m; None: the
        lengths of ``params/lines.yaml`` (0 there: no hose).
    hose_master_m, hose_slave_m : float, optional
        One side's hose length, m, instead of ``hose_m`` (the MRI
        installation: hoses on the slave only, ``hose_slave_m=5``,
        ``hose_master_m=0``); None: ``hose_m``.
    supply_Pa : float, optional
        Supply pressure of both sides, Pa absolute, with the valve refitted
        at it (:meth:`pneu_sim.config.loader.Model.plant_parts`; the paper's rig: 3e5);
        None: ``plant.yaml``'s.
    motion : str
        The operator's intended motion, one of :data:`MOTIONS` (``press-hold``
        needs the soft or stiff environment).
    sensor_noise : float
        The rig sensors' noise (the standard deviations of ``params/rig.yaml``'s
        position and force noise) times this; ``plant="rig"`` only.
    """

    environment: str = option(
        flag="ENV", parse=parse_text, help=f"environment: {', '.join(ENVIRONMENTS)}", choices=ENVIRONMENTS,
        check=choice_of(ENVIRONMENTS, "environment"),
        doc="`free` (no obstacle), `soft` or `stiff` (Eq. 18, `params/environment.yaml`)",
        params=(_side_param("environment", "stiff", "environment (environment.yaml): the slave's, and the obstacle "
                            "a press-hold motion presses on", choices=ENVIRONMENTS),))
    delay_s: float = option(
        flag="DELAY", help="one-way delay, s (e.g. 0.1)", unit="s", check=_delay_check,
        doc=f"one-way delay of the channel, s, in [0, {MAX_DELAY_S:g}]",
        params=(_channel_param("delay_s", 0.0, "one-way delay, s (changeable while running)", read_only=False,
                               low=0.0, high=60.0),
                NodeParam(ParamSpec("expected_delay_s", 0.0, "one-way delay of the channel, s: samples older than "
                                    "this + safety.stale_margin_s are stale", low=0.0, high=60.0), SIDES,
                          lambda sc, _role: sc.expected_delay_ns / 1e9)))
    jitter_s: float = option(
        0.0, flag="--jitter", metavar="S", text_default="0", help="delay jitter (std. dev.), s", unit="s",
        check=finite_seconds, doc="standard deviation of a Gaussian jitter on each sample's delay, s",
        params=(_channel_param("jitter_s", 0.0, "standard deviation of a Gaussian jitter on each sample's delay, s "
                               "(changeable)", read_only=False, low=0.0, high=60.0),))
    loss: float = option(
        0.0, flag="--loss", metavar="P", text_default="0", help="sample loss probability in [0, 1)",
        check=_loss_check, doc="probability in [0, 1) that a sample is lost",
        params=(_channel_param("loss", 0.0, "probability in [0, 1) that a sample is lost (changeable)",
                               read_only=False, low=0.0, high=1.0),))
    gains: str = option(
        "sim", flag="--gains", metavar="GAINS", text_default="sim", parse=parse_text,
        help="gain set in params/control.yaml (sim, exp)",
        doc="the paper's simulation (C_y = 800 V/m, C_f = 4 V/N) or experimental (500 V/m, 0.5 V/N) gains, or "
            "another set of `params/control.yaml`",
        params=(_side_param("gains", "sim", "gain set of control.yaml (sim: C_y = 800 V/m, C_f = 4 V/N; exp: "
                            "500 V/m, 0.5 V/N)"),))
    architecture: str = option(
        "4ch", flag="--arch", metavar="ARCH", text_default="4ch", parse=parse_text,
        help=f"architecture: {', '.join(ARCHITECTURES)}", choices=ARCHITECTURES.names, check=ARCHITECTURES.problem,
        doc="the control law ([Control](model-and-control.md#control)): "
            + "; ".join(f"`{e.name}`: {e.summary}" for e in ARCHITECTURES.values()),
        params=(_side_param("arch", "4ch", f"control law: {', '.join(ARCHITECTURES)}", choices=ARCHITECTURES.names,
                            of=_field("architecture")),))
    duration_s: float = option(
        10.0, flag="--duration", metavar="S", text_default="10", help="run length, s", unit="s",
        check=_duration_check, doc=f"run length, s, in (0, {MAX_DURATION_S:g}]",
        params=(NodeParam(ParamSpec("duration_s", 0.0, "run length, s (0: until stopped)", low=0.0, high=1e6),
                          (*SIDES, *CHANNEL), _field("duration_s")),))
    seed: int = option(
        0, flag="--seed", metavar="N", text_default="0", parse=parse_integer, help="seed of the channel's draws",
        check=_seed_check, doc="seed of the channel's random draws and of the rig's sensor noise",
        params=(_channel_param("seed", 0, "seed of the channel's random draws", low=0),
                _side_param("seed", 0, "the scenario's seed (the rig's sensor noise of this side is drawn from it)",
                            low=0)))
    order: str = option(
        "fifo", flag="--order", metavar="ORDER", text_default="fifo", parse=parse_text,
        help=f"channel order policy: {', '.join(ORDER_POLICIES)}", choices=ORDER_POLICIES, check=_order_check,
        doc="`fifo`: the channel never reorders, like an in-order transport; `latest`: a sample overtaken by a "
            "newer one is dropped (counted as stale)",
        params=(_channel_param("order", "fifo", "fifo: never reorder; latest: drop a sample overtaken by a newer one",
                               choices=ORDER_POLICIES),))
    outage: tuple[float, float] | None = option(
        None, flag="--outage", metavar="START:LENGTH", parse=parse_interval,
        help="cut the link: the channel drops everything sent in [START, START+LENGTH) s", unit="s",
        check=_outage_check, doc="cut the link: the channel drops every sample sent in that window, both "
        "directions ([deployment.md](deployment.md#faults))",
        params=(_channel_param("outage_start_s", 0.0, "cut link: start, s after the run's start", low=0.0, high=1e6,
                               of=_outage_part(0)),
                _channel_param("outage_length_s", 0.0, "cut link: length, s (0: no outage)", low=0.0, high=1e6,
                               of=_outage_part(1))))
    enable_at: tuple[float, ...] = option(
        (), flag="--enable-at", metavar="S[,S...]", parse=parse_times, unit="s", launch=False,
        help="times (s) at which the operator re-enables the slave after a safe hold",
        doc="times at which the operator re-enables the slave after a safe hold (the `/slave/enable` service; "
            "[deployment.md](deployment.md#faults))")
    plant: str = option(
        "paper", flag="--plant", metavar="PLANT", text_default="paper", parse=parse_text, choices=PLANTS.names,
        help=f"plant model: {', '.join(PLANTS)} (rig: friction, leakage and sensors of params/rig.yaml)",
        check=PLANTS.problem, doc="the simulated plant: " + "; ".join(f"`{e.name}`: {e.summary}"
                                                                      for e in PLANTS.values()),
        params=(_side_param("plant", "paper", "simulated plant: " + ", ".join(PLANTS), choices=PLANTS.names),))
    hose_m: float | None = option(
        None, flag="--hose", metavar="L_M", parse=parse_optional_number, unit="m", check=check_hose,
        help=f"length of the hoses valve-chamber on both sides, m, in [0, {MAX_HOSE_M:g}] "
             "(default: params/lines.yaml's)",
        doc=f"the hoses between valves and chambers on both sides, m, in [0, {MAX_HOSE_M:g}] (default: "
            "`params/lines.yaml`'s, 0)",
        params=(_side_param("hose_m", -1.0, f"length of this side's two hoses valve-chamber (simulated plant), m, "
                            f"in [0, {MAX_HOSE_M:g}] (-1: the lengths of lines.yaml)", low=-1.0, high=MAX_HOSE_M,
                            of=lambda sc, role: sentinel(sc.side_hose_m(role)), back=unsentinel, per_side=True),))
    hose_master_m: float | None = option(
        None, flag="--hose-master", metavar="L_M", parse=parse_optional_number, unit="m", check=check_hose,
        help="the master's hoses only, m (default: --hose)", doc="the master's hoses instead (default: `--hose`)",
        reaches=("master",))
    hose_slave_m: float | None = option(
        None, flag="--hose-slave", metavar="L_M", parse=parse_optional_number, unit="m", check=check_hose,
        help="the slave's hoses only, m (default: --hose; beside an MRI room: --hose-slave 5, the master's valves "
             "on its cylinder)",
        doc="the slave's hoses instead (default: `--hose`). Beside an MRI room only the slave's valves stay outside "
            "the shielded room: `--hose-slave 5` (the master's line at 0 m)", reaches=("slave",))
    supply_Pa: float | None = option(
        None, flag="--supply", metavar="P_PA", parse=parse_optional_number, unit="Pa", check=check_supply,
        help="supply pressure of both sides, Pa absolute, the valve refitted at it (default: params/plant.yaml's; "
             "the paper's rig: 3e5)",
        doc=f"supply pressure of both sides, Pa absolute, in [{_sci(MIN_SUPPLY_PA)}, {_sci(MAX_SUPPLY_PA)}]; the valve's "
            "characteristic (`valve.yaml`'s physical model) is refitted at it on the grid `valve_fit.yaml` was "
            "fitted on (default: `plant.yaml`'s 5.2e5). The paper's rig ran at 3 bar: `--supply 3e5`",
        params=(_side_param("supply_Pa", -1.0, f"supply pressure of the simulated plant, Pa absolute, in "
                            f"[{_sci(MIN_SUPPLY_PA)}, {_sci(MAX_SUPPLY_PA)}], the valve refitted at it (-1: plant.yaml's)",
                            low=-1.0, high=MAX_SUPPLY_PA, of=lambda sc, _role: sentinel(sc.supply_Pa),
                            back=unsentinel),))
    motion: str = option(
        "cycle", flag="--motion", metavar="MOTION", text_default="cycle", parse=parse_text, choices=MOTIONS,
        check=choice_of(MOTIONS, "motion"),
        help=f"the operator's intended motion: {', '.join(MOTIONS)} (press-hold: from rest "
             f"{APPROACH_M * 1e3:g} mm before the obstacle, press with {PRESS_FORCE_N:g} N and hold)",
        doc="the operator's intended motion: `cycle` is `params/hand.yaml`'s push to the obstacle and back "
            f"(Eq. 17); `press-hold` starts both sides at rest {APPROACH_M * 1e3:g} mm before the obstacle and "
            f"presses until the hand's spring in series with the obstacle holds {PRESS_FORCE_N:g} N, then holds "
            "(the held-contact run of the stability sweeps; soft or stiff only)",
        params=(_side_param("motion", "cycle", "the operator's intended motion (simulated plant): cycle (hand.yaml's "
                            "push to the obstacle and back) or press-hold (both sides start at rest 5 mm before the "
                            "environment's obstacle, the hand presses with 3 N and holds)", choices=MOTIONS),))
    sensor_noise: float = option(
        1.0, flag="--sensor-noise", metavar="SCALE", text_default="1", check=_noise_scale_check,
        help=f"scale of the rig sensors' noise, in [0, {MAX_NOISE_SCALE:g}] (0: none; 1: params/rig.yaml's; "
             "--plant rig)",
        doc=f"the rig's sensor noise (position and force; `params/rig.yaml`'s standard deviations) times this, in "
            f"[0, {MAX_NOISE_SCALE:g}]: how the controllers fare with better or worse sensors (`--plant rig` only; "
            "the quantization stays)",
        params=(_side_param("sensor_noise", 1.0, f"the rig sensors' noise (position, force) times this, in "
                            f"[0, {MAX_NOISE_SCALE:g}] (simulated rig plant; 1: rig.yaml's)", low=0.0,
                            high=MAX_NOISE_SCALE),))

    def __post_init__(self) -> None:
        for f, opt in options(Scenario):
            problem = opt.check(getattr(self, f.name)) if opt.check is not None else None
            if problem:
                raise ScenarioError(opt.flag, problem)
        if not all(math.isfinite(t) and 0.0 <= t <= self.duration_s for t in self.enable_at):
            raise ScenarioError("--enable-at", f"each time must be in [0, duration], got {self.enable_at!r}")
        if self.motion == "press-hold" and self.environment == "free":
            raise ScenarioError("--motion", "press-hold needs an obstacle: soft or stiff")
        if self.sensor_noise != 1.0 and self.plant != "rig":
            raise ScenarioError("--sensor-noise", f"the {self.plant} plant's sensors are exact: needs --plant rig")

    @property
    def hoses(self) -> float | HoseLengths | None:
        """The run's ``hose_m`` for the plant: one length for both sides, or :class:`~pneu_sim.model.rig.HoseLengths`."""
        if self.hose_master_m is None and self.hose_slave_m is None:
            return self.hose_m
        return HoseLengths(master_m=self.hose_m if self.hose_master_m is None else self.hose_master_m,
                           slave_m=self.hose_m if self.hose_slave_m is None else self.hose_slave_m)

    def side_hose_m(self, role: str) -> float | None:
        """Side ``role``'s hose length, m (None: ``lines.yaml``'s)."""
        return side_hose(self.hoses, role)

    def _describe_hoses(self) -> str:
        hoses = self.hoses
        if hoses is None:
            return ""
        if not isinstance(hoses, HoseLengths):
            return f", hose {hoses:g} m"
        return "".join(f", {role} hose " + ("lines.yaml's" if hoses.of(role) is None else f"{hoses.of(role):g} m")
                       for role in ROLES)

    def describe(self) -> str:
        """One line naming every choice, for the command-line summaries."""
        return (f"{self.environment}, delay {self.delay_s:g} s, jitter {self.jitter_s:g} s, loss {self.loss:g}, "
                f"order {self.order}, gains {self.gains}, {self.architecture}, {self.duration_s:g} s, seed {self.seed}"
                + ("" if self.outage is None else f", outage {self.outage[0]:g}+{self.outage[1]:g} s")
                + ("" if not self.enable_at else f", enable at {','.join(f'{t:g}' for t in self.enable_at)} s")
                + f", plant {self.plant}" + self._describe_hoses()
                + ("" if self.supply_Pa is None else f", supply {self.supply_Pa:g} Pa")
                + ("" if self.motion == "cycle" else f", motion {self.motion}")
                + ("" if self.sensor_noise == 1.0 else f", sensor noise x{self.sensor_noise:g}"))

    @property
    def delay_ns(self) -> int:
        return int(round(self.delay_s * NS_PER_S))

    @property
    def jitter_ns(self) -> int:
        return int(round(self.jitter_s * NS_PER_S))

    @property
    def expected_delay_ns(self) -> int:
        """One-way delay the sides expect (the nominal delay plus four jitter deviations), ns."""
        return self.delay_ns + 4 * self.jitter_ns


def press_points(model: Model, environment: str) -> tuple[float, float, float]:
    """Where a press-hold run starts and where the hand presses to: ``(y0, target, compliance)``.

    ``y0`` is :data:`APPROACH_M` before ``y_c`` (m); ``target`` is where the hand's spring (Eq. 17) in series
    with the environment's holds :data:`PRESS_FORCE_N` (m); ``compliance`` is that series compliance, m/N.

    Raises
    ------
    ScenarioError
        ``environment`` is free (naming ``--env``).
    """
    env = model.environments[environment]
    if env.is_free:
        raise ScenarioError("--env", "the contact analysis needs soft or stiff")
    compliance = 1.0 / env.stiffness_N_per_m + 1.0 / model.hand.stiffness_N_per_m
    return env.contact_position_m - APPROACH_M, env.contact_position_m + PRESS_FORCE_N * compliance, compliance


def hand_motion(model: Model, environment: str | None, motion: str = "cycle") -> tuple[float, Any]:
    """The sides' common start position (m) and the hand's intended motion ``t -> (m, m/s)`` of ``motion``.

    ``cycle``: ``hand.yaml``'s start and :class:`~pneu_sim.model.hand.IntendedMotion` (``environment`` unused);
    ``press-hold``: :func:`press_points`'s start and a :class:`~pneu_sim.model.hand.PressAndHold` to its target
    in :data:`RISE_S`.

    Raises
    ------
    ScenarioError
        An unknown motion, or press-hold without an obstacle (naming ``--motion``).
    """
    if motion == "cycle":
        return model.hand.start_m, IntendedMotion(model.hand)
    if motion != "press-hold":
        raise ScenarioError("--motion", f"unknown motion {motion!r}; choose one of {', '.join(MOTIONS)}")
    if environment is None or model.environments[environment].is_free:
        raise ScenarioError("--motion", "press-hold needs an obstacle: soft or stiff")
    y0, target, _compliance = press_points(model, environment)
    return y0, PressAndHold(y0, target, RISE_S)


def default_bag_dir(scenario: Scenario, prefix: str = "") -> Path:
    """``bags/<prefix><env>_<delay>_<UTC time>/`` under the current directory."""
    import datetime as _dt

    stamp = _dt.datetime.now(_dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    return Path("bags") / f"{prefix}{scenario.environment}_{scenario.delay_s:g}_{stamp}"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario's arguments (one per field of the table), then ``--params-dir``: what ``simulate``,
    ``orchestrate`` and ``host`` accept."""
    for f, opt in options(Scenario):
        if opt.positional:
            parser.add_argument(f.name, metavar=opt.flag, help=opt.help)
        else:
            parser.add_argument(opt.flag, dest=f.name, default=opt.text_default, metavar=opt.metavar, help=opt.help)
    parser.add_argument("--params-dir", default=None, metavar="DIR",
                        help="parameter directory (default: the project's params/)")


def scenario_from_texts(texts: dict[str, str | None]) -> Scenario:
    """The scenario of field texts (a field missing or None: its default); each parsed by its option, the whole
    checked once (:class:`Scenario`).  Raises :class:`ScenarioError` naming the flag."""
    values: dict[str, Any] = {}
    for f, opt in options(Scenario):
        text = texts.get(f.name)
        if text is None:
            if f.default is MISSING:
                raise ScenarioError(opt.flag, "required")
            continue
        values[f.name] = opt.parse(opt.flag, text)
    return Scenario(**values)


def scenario_from_args(ns: argparse.Namespace) -> Scenario:
    """Validated :class:`Scenario` from arguments parsed with :func:`add_arguments`."""
    return scenario_from_texts({f.name: getattr(ns, f.name) for f, _opt in options(Scenario)})


__all__ = ["APPROACH_M", "MOTIONS", "ORDER_POLICIES", "PRESS_FORCE_N", "RISE_S", "Scenario", "add_arguments",
           "default_bag_dir", "hand_motion", "press_points", "scenario_from_args",
           "scenario_from_texts"]
