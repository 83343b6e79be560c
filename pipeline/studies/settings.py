"""The settings of each analysis, as its study file declares them: one frozen dataclass per table.

Every key is declared once, here, with :func:`pipeline.studies.schema.key` (type, unit, default,
meaning, allowed values); :func:`pipeline.studies.study_file.load_study` validates a study file
against the declaration of its ``analysis`` and returns the typed settings the runners receive.
The reference page ``docs/study_files.md`` is generated from the same declarations
(:func:`reference_page`)::

    python -m pipeline.studies docs/study_files.md
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from muscles.fatigue import CEILINGS
from muscles.parameters import FiberType
from pipeline.errors import InputError, check_name
from pipeline.multibody.forward_dynamics import IntegratorSettings
from pipeline.musculoskeletal.activation_dynamics import DEFAULT_TAU_FALL, DEFAULT_TAU_RISE
from pipeline.musculoskeletal.activation_sources import INTERPOLATIONS
from pipeline.musculoskeletal.fibers import SEMANTICS, TENDONS
from pipeline.musculoskeletal.muscle_set import MuscleSet, fiber_types_from_spec
from pipeline.optimization.frame_problem import COSTS
from pipeline.studies.schema import declare_fields, key, reference

Vector3 = tuple[float, float, float]

SOLVE_IVP_METHODS = ("RK23", "RK45", "DOP853", "Radau", "BDF", "LSODA")
"""The integrators of scipy.integrate.solve_ivp, by name."""

FRAMES_RULES = ("motion",)
"""``[time] frames``: every frame of the measured motion."""

ANALYSIS_NAMES = ("isolated", "inverse", "forward")
"""The analyses, in the order of the reference page."""

LIMIT_RULES = ("enforce", "ignore")
"""What the set-up does with a driver or initial angle outside its joint's URDF ``<limit>``: refuse the
study, or let it through (:mod:`pipeline.studies.inputs`)."""

_TITLE_CONTROLS_ALLOWED = "\n\r\t"


def _title(file: Path, item: str, value) -> str:
    """The study's title: free text (commas, quotes, line breaks…), which the tables write on one line
    (:func:`pipeline.io.tables.one_line`) and the plots draw as it is; other control characters are refused."""
    if not isinstance(value, str):
        raise InputError(f"must be a string, got {value!r}", file=file, item=item)
    for ch in value:
        if not ch.isprintable() and not ch.isspace() and ch not in _TITLE_CONTROLS_ALLOWED:
            raise InputError(f"holds the control character U+{ord(ch):04X}", file=file, item=item,
                             fix="write the title as plain text")
    return value


@dataclass(frozen=True, kw_only=True)
class StudySettings:
    """The keys every study file has. Not keys: ``file``, the study file itself, and ``document``, the
    TOML it was read from (for variants, :func:`pipeline.notebook.variant`; ``dataclasses.replace``
    does not update it)."""

    file: Path
    document: dict = field(default_factory=dict, compare=False, repr=False)
    analysis: str = key("the analysis to run", choices=ANALYSIS_NAMES)
    title: str = key("title of the figures, tables and summary (any text but control characters)", "",
                     default_text="the file's name", parse=_title)

    def error(self, item: str, problem: str, fix: str | None = None) -> InputError:
        """An :class:`InputError` about ``item`` (a dotted key) of this study file."""
        return InputError(problem, file=self.file, item=item, fix=fix)


# ---------------------------------------------------------------------------
# Tables shared by the analyses
# ---------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class TimeSettings:
    """The frames: ``start + k·step`` up to ``end``, or (inverse studies with a ``[motion]``) with
    ``frames = "motion"`` every frame of the measured, filtered motion in [start, end], on OpenSim's
    grid (:meth:`pipeline.io.motion.MeasuredMotion.opensim_times`). The frames must lie within the
    samples of the `[motion]` and of the `[external_loads]` data (a filter's padding is not data)."""

    start: float = key("first frame", 0.0, unit="s")
    end: float = key("last frame (at most)", unit="s")
    step: float | None = key("time between frames", None, unit="s", above=0.0,
                             default_text="**required** unless `frames` is given")
    frames: str | None = key('`"motion"`: every frame of the measured motion in [start, end], instead of a step '
                             '(inverse studies with a [motion])', None, choices=FRAMES_RULES)

    def check(self) -> None:
        if not self.end > self.start:
            raise InputError(f"must be after time.start = {self.start}, got {self.end}", item="end")
        if self.frames is not None and self.step is not None:
            raise InputError("give step or frames, not both", item="step", fix="remove one of them")
        if self.frames is None and self.step is None:
            raise InputError("missing", item="step", fix="add 'step' to [time]")


@dataclass(frozen=True, kw_only=True)
class PointLoadSettings:
    """A constant point load on a link (one ``[[load]]`` table per load)."""

    link: str = key("the link it acts on")
    xyz: Vector3 = key("point of application, in the link frame", (0.0, 0.0, 0.0), unit="m")
    force: Vector3 = key("force, in ground", unit="N")


@dataclass(frozen=True, kw_only=True)
class FatigueModelSettings:
    """How the three-compartment fatigue model recruits (thesis Eq. 2.12–2.17)."""

    ceiling: str = key("recruitment ceiling of a fiber type: up to its share p_k, or up to its residual "
                       "capacity MA_k + MR_k", "share", choices=CEILINGS)
    rest_recovery: float = key("Looft et al.'s r (3CC-r): recovery rate R·r while the target load is 0; "
                               "1 = the thesis", 1.0, minimum=0.0)


@dataclass(frozen=True, kw_only=True)
class FatigueSettings(FatigueModelSettings):
    """Fatigue in the loop: the residual capacity RC of each muscle limits its force (Eq. 2.13)."""

    enabled: bool = key("fatigue in the loop (muscles without fiber types stay fresh)", False)


def _check_axes(axes: str) -> None:
    if len(axes) != 3 or any(a not in "xyz" for a in axes) or axes[0] == axes[1] or axes[1] == axes[2]:
        raise InputError(f"{axes!r} is not a rotation sequence", item="axes",
                         fix='give three axes, consecutive ones different, e.g. "zxy"')


# ---------------------------------------------------------------------------
# analysis = "inverse"
# ---------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class MotionSettings:
    """A measured motion (CSV, .mot, .sto) whose columns drive the joints."""

    file: Path = key("the motion table, relative to the study file")
    lowpass_hz: float = key("low-pass cutoff of the coordinates; 0 = unfiltered", 6.0, unit="Hz", minimum=0.0)
    filter: str = key('"opensim": padding, 3rd-order IIR both ways, quintic splines (as OpenSim\'s tools); '
                      '"butterworth": 4th-order zero lag', "opensim", choices=("opensim", "butterworth"))


@dataclass(frozen=True, kw_only=True)
class DriverSettings:
    """The driver of one moving joint (a table per joint of the URDF): a constant angle, or a column of
    the motion (the default)."""

    angle_deg: float | None = key("a constant angle", None, unit="deg")
    angle: float | None = key("a constant angle", None, unit="rad")
    column: str | None = key("the motion's column of this joint's angle", None, default_text="the joint's name")
    bounded: bool = key("|λ| ≤ ε: the muscles must hold this joint (false: the driver takes what they leave)",
                        False)
    limits: str = key('"enforce": refuse an angle outside the joint\'s URDF `<limit>` (the first frame outside '
                      'is named); "ignore": drive it there (a measured motion slightly outside the model\'s range)',
                      "enforce", choices=LIMIT_RULES)

    def check(self) -> None:
        given = [k for k in ("angle_deg", "angle", "column") if getattr(self, k) is not None]
        if len(given) > 1:
            raise InputError(f"gives {' and '.join(given)}", fix="give one of angle_deg, angle or column")


@dataclass(frozen=True, kw_only=True)
class PoseDriverSettings:
    """The floating joint: its child link frame follows motion columns,
    X = Trans(translation)·R(rotation) after the joint's origin."""

    translation: tuple[str, ...] = key("motion columns of the translation, in ground", unit="m", length=3)
    rotation: tuple[str, ...] = key("motion columns of the rotation angles", length=3)
    axes: str = key('body-fixed rotation sequence of `rotation` ("zxy": R = Rz Rx Ry, OpenSim\'s ground_pelvis)',
                    "zxy")

    def check(self) -> None:
        _check_axes(self.axes)


@dataclass(frozen=True, kw_only=True)
class ExternalLoadsSettings:
    """Ground reactions from an OpenSim ExternalLoads file (forces and points in ground); forces on
    bodies the model lacks are skipped (and listed in the summary)."""

    file: Path = key("the ExternalLoads XML file, relative to the study file")
    lowpass_hz: float = key("low-pass cutoff of the force data; 0 = unfiltered, as OpenSim", 0.0, unit="Hz",
                            minimum=0.0)


@dataclass(frozen=True, kw_only=True)
class OptimizationSettings:
    """The per-frame problem (thesis Eq. 3.54–3.56)."""

    cost: str = key("Σa², ΣF_CE², Σσ³ or the largest activation", "activation2", choices=COSTS)
    epsilon: float = key("bound |λ| ≤ ε on the bounded drivers", 1e-3, unit="N·m", minimum=0.0)
    physiological: bool = key("false: F̂_CE = F0 and F_PE = 0 (non-physiological muscles, §4.4)", True)
    reserves: bool = key("continue past frames the muscles cannot hold, with the least reserve torque "
                         "(false: such a frame ends the run)", False)
    semantics: str = key('"thesis": F_PE + a·F̂_CE of the muscle set\'s model, F·cos α along the path; "opensim": '
                         "OpenSim's StaticOptimization: each muscle's active fiber force at full activation from "
                         "its own curves with a rigid tendon, along the tendon (F0·f_L·f_V·cos α), no passive "
                         "force, and with physiological = false a·F0 along the tendon", "thesis", choices=SEMANTICS)
    minimum_activation: float | None = key("the activation floor of every muscle (OpenSim's static optimisation: "
                                           "min_control, by default Thelen2003Muscle's minimum_activation 0.01)",
                                           None, minimum=0.0, maximum=1.0, default_text="each muscle's a_min")
    activation_dynamics: bool = key("bound each frame's activations by what activation dynamics reach from the "
                                    "previous frame's with excitations in [0, 1] over the frame step (Modified Static "
                                    "Optimization, thesis §5.2; docs/mso.md)", False)
    initial_activation: float | None = key("with activation_dynamics: every muscle's activation one frame step before "
                                           "the first frame, which bounds the first frame (taken within each "
                                           "muscle's [a_min, a_max])", None, minimum=0.0, maximum=1.0,
                                           default_text="none: the first frame is free")
    tau_rise: float | None = key("activation time constant of Eq. 2.1 for every muscle of a thesis muscle set (the "
                                 "rate bounds and the excitations); a thelen2003 set gives each muscle's own",
                                 None, unit="s", above=0.0, default_text=f"{DEFAULT_TAU_RISE:g}")
    tau_fall: float | None = key("deactivation time constant of Eq. 2.1, as tau_rise", None, unit="s", above=0.0,
                                 default_text=f"{DEFAULT_TAU_FALL:g}")

    def check(self) -> None:
        if self.initial_activation is not None and not self.activation_dynamics:
            raise InputError("has no effect without activation_dynamics = true", item="initial_activation",
                             fix="add activation_dynamics = true, or remove initial_activation")
        rise = DEFAULT_TAU_RISE if self.tau_rise is None else self.tau_rise
        fall = DEFAULT_TAU_FALL if self.tau_fall is None else self.tau_fall
        if rise > fall:     # Eq. 2.2: c1 = 1/tau_rise - 1/tau_fall >= 0; beyond it some rises have no excitation
            raise InputError(f"{rise:g} s is longer than tau_fall {fall:g} s (Eq. 2.1 activates faster than it "
                             "deactivates: c1 = 1/tau_rise - 1/tau_fall >= 0)", item="tau_rise",
                             fix="give a tau_rise no longer than tau_fall (the thesis's muscles: 0.015 s and 0.05 s)")


@dataclass(frozen=True, kw_only=True)
class PlotSettings:
    """Extra figures."""

    groups: dict[str, tuple[str, ...]] = key("named groups of muscles: group_activations.png (a panel per group) "
                                             "and group_forces.png (Σ F_CE + F_PE per group); a group's name is "
                                             "one word like a muscle's, its _ drawn as a space",
                                             default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class InverseSettings(StudySettings):
    """Inverse dynamics with muscles on a prescribed motion (thesis §3.4–3.5, §4.2–4.4):
    :mod:`pipeline.studies.inverse`.

    Not a key: ``muscle_set``, a muscle set to use instead of reading ``muscles`` (a sweep's variant:
    the file's set as the sweep edits it in memory, :mod:`pipeline.sweeps.variants`); None reads the file."""

    muscle_set: MuscleSet | None = field(default=None, repr=False)

    urdf: Path = key("the limb, relative to the study file")
    muscles: Path | None = key("the muscle set; none: inverse dynamics (every driver takes its joint's generalized "
                               "force; `bounded` has no muscles to hold it and is ignored)", None)
    tendon: str = key('"rigid": the muscle set\'s rigid tendons; "elastic": Thelen2003\'s elastic tendons, each '
                      "frame's fibers in equilibrium with their tendons at the frame's activations, the QP and the "
                      "equilibrium iterated to a fixed point (a thelen2003 muscle set, semantics = \"thesis\", "
                      "physiological, no fatigue; docs/elastic_static_optimization.md)", "rigid", choices=TENDONS)
    gravity: Vector3 = key("gravity, in ground", (0.0, 0.0, -9.81), unit="m/s²")
    time: TimeSettings = key("the frames")
    motion: MotionSettings | None = key("a measured motion", None)
    drivers: dict[str, DriverSettings] = key("one table per moving joint of the URDF", default_factory=dict,
                                             entry="joint")
    pose_drivers: dict[str, PoseDriverSettings] = key("a table for the floating joint, if the URDF has one",
                                                      default_factory=dict, entry="joint")
    external_loads: ExternalLoadsSettings | None = key("measured ground reactions", None)
    load: tuple[PointLoadSettings, ...] = key("constant point loads", ())
    optimization: OptimizationSettings = key("the per-frame problem", default_factory=OptimizationSettings)
    fatigue: FatigueSettings = key("fatigue in the loop", default_factory=FatigueSettings)
    plots: PlotSettings = key("extra figures", default_factory=PlotSettings)


# ---------------------------------------------------------------------------
# analysis = "forward"
# ---------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class ActivationSettings:
    """The prescribed activations (or excitations) of the muscles."""

    file: Path = key("CSV, OpenSim .sto/.mot or Apollo .act (Appendix A.2); columns <muscle> or "
                     "<muscle>.activation (a muscles.csv of an inverse study works); an .act without names "
                     "in the set's order")
    kind: str = key('"excitation": the table holds u(t) and a(t) follows Eq. 2.1', "activation",
                    choices=("activation", "excitation"))
    interpolation: str = key('between the rows of an activation table: "pchip" (C¹, stays in [0, 1]), "linear", '
                             'or "cubic" (C² spline clipped to [0, 1], for smooth tables)', "pchip",
                             choices=INTERPOLATIONS)
    tau_rise: float = key("activation time constant (excitation only)", DEFAULT_TAU_RISE, unit="s", above=0.0)
    tau_fall: float = key("deactivation time constant (excitation only)", DEFAULT_TAU_FALL, unit="s", above=0.0)
    initial: float | None = key("a(t0) (excitation only)", None, minimum=0.0, maximum=1.0, default_text="u(t0)")


@dataclass(frozen=True, kw_only=True)
class InitialStateSettings:
    """The initial state, made consistent (Eq. 3.58–3.59); joints not named start at 0."""

    angles: dict[str, float] = key("joint → initial angle", unit="rad", default_factory=dict)
    angles_deg: dict[str, float] = key("joint → initial angle", unit="deg", default_factory=dict)
    rates: dict[str, float] = key("joint → initial rate", unit="rad/s", default_factory=dict)
    limits: str = key('"enforce": refuse an initial angle outside its joint\'s URDF `<limit>`; "ignore": start '
                      "there (the motion may leave the limits either way: nothing stops a joint)", "enforce",
                      choices=LIMIT_RULES)

    def check(self) -> None:
        twice = sorted(set(self.angles) & set(self.angles_deg))
        if twice:
            raise InputError(f"joint(s) {', '.join(twice)} given in angles and in angles_deg",
                             fix="give each joint's angle once")


declare_fields(
    IntegratorSettings,
    method=key("a scipy.integrate.solve_ivp method", choices=SOLVE_IVP_METHODS),
    rtol=key("relative tolerance of the integrator", above=0.0),
    atol=key("absolute tolerance of the integrator", unit="state units", above=0.0),
    alpha=key("Baumgarte stabilization rate α (γ − 2α Φ̇ − β² Φ)", unit="1/s", minimum=0.0),
    beta=key("Baumgarte stabilization rate β", unit="1/s", minimum=0.0),
    project=key("after each output interval, put the state back on Φ = 0, Φq q̇ = ν"),
    consistent=key("make (q0, q̇0) consistent first (Eq. 3.58–3.59)"),
    max_step=key("longest step of the integrator (inf: no cap)", unit="s", above=0.0),
)


@dataclass(frozen=True, kw_only=True)
class ForwardFatigueSettings(FatigueSettings):
    """Fatigue along the prescribed activations (:func:`pipeline.analyses.muscle_forward_dynamics.fatigue_history`)."""

    step: float = key("longest fatigue step", 0.01, unit="s", above=0.0)


@dataclass(frozen=True, kw_only=True)
class CardioidSettings:
    """The muscle-model verification picture (thesis §4.1, Figure 4.4): cardioid.png."""

    muscle: str = key("the muscle whose (L, L̇, F_CE) loop is drawn on its F_CE surface")


@dataclass(frozen=True, kw_only=True)
class CapsuleSettings:
    """An extra shape for playback (one ``[[scene.capsule]]`` table each)."""

    link: str = key("the link it is drawn in")
    a: Vector3 = key("one end, in the link frame", (0.0, 0.0, 0.0), unit="m")
    b: Vector3 = key("the other end, in the link frame", unit="m")
    radius: float = key("radius", 0.012, unit="m", above=0.0)


@dataclass(frozen=True, kw_only=True)
class SceneSettings:
    """Extra shapes in the 3D scene."""

    capsule: tuple[CapsuleSettings, ...] = key("capsules", ())


def _results_folder(file: Path, item: str, value) -> Path:
    """A results folder named by a study file (relative to its folder), which must exist."""
    if not isinstance(value, str):
        raise InputError(f"must be a folder name (a string), got {value!r}", file=file, item=item)
    path = (Path(file).parent / value).resolve()
    if not path.is_dir():
        problem = f"{path} is a file, not a results folder" if path.exists() else f"folder not found: {path}"
        raise InputError(problem, file=file, item=item,
                         fix="run the inverse study first (python -m pipeline run STUDY --out DIR) and name DIR, "
                             "relative to this study file")
    return path


ROUND_TRIP_SOURCES = ("excitation", "activation")
"""What a round trip takes from the inverse run's ``muscles.csv``: ``<muscle>.excitation`` or ``.activation``."""


@dataclass(frozen=True, kw_only=True)
class InverseRunSettings:
    """A round trip: the excitations or activations an inverse study solved drive this forward run, with that
    study's limb, muscles, gravity, loads (point loads and measured ground reactions, sampled during the
    run) and prescribed base (its floating joint's pose driver), from the state of its kinematics at the
    first frame; the joints' angles are compared with the inverse run's (round_trip.csv; docs/mso.md)."""

    study: Path = key("the inverse study file, relative to this study file")
    results: Path = key("the results folder its run wrote (python -m pipeline run STUDY --out DIR), relative to this "
                        "study file", parse=_results_folder, type_text="folder")
    use: str = key('"excitation": its `<muscle>.excitation` columns, held from frame to frame, through activation '
                   'dynamics (exact; with the inverse study\'s time constants); "activation": its activations, '
                   "interpolated", "excitation", choices=ROUND_TRIP_SOURCES)
    interpolation: str = key('with use = "activation": between the frames, "pchip", "linear" or "cubic"', "pchip",
                             choices=INTERPOLATIONS)
    driver_torques: bool = key("apply the inverse run's driver efforts (joint_moments.csv: .driver + .reserve, "
                               "cubic spline between frames) as joint torques: the free drivers' (the gait leg's "
                               "hips), the bounded drivers' (within ±ε) and any reserves", True)
    start: float | None = key("first frame: the first frame of the inverse run at or after it", None, unit="s",
                              default_text="the inverse run's first")
    end: float | None = key("last frame: the last frame of the inverse run at or before it", None, unit="s",
                            default_text="the inverse run's last solved")

    def check(self) -> None:
        if self.start is not None and self.end is not None and not self.end > self.start:
            raise InputError(f"must be after start = {self.start}, got {self.end}", item="end")


FROM_THE_INVERSE_STUDY = ("urdf", "muscles", "gravity", "physiological", "tendon", "time", "activations", "initial",
                          "load", "fatigue")
"""The keys of a forward study that a round trip (``[inverse]``) takes from the inverse study and its run."""


@dataclass(frozen=True, kw_only=True)
class ForwardSettings(StudySettings):
    """Forward dynamics driven by muscle activations, the thesis's "MOTION" analysis (§3.6, §4.1), or a round
    trip from an inverse study's results (``[inverse]``): :mod:`pipeline.studies.forward`.

    Not a key: ``muscle_set``, as for an inverse study."""

    muscle_set: MuscleSet | None = field(default=None, repr=False)

    urdf: Path | None = key("the mechanism, relative to the study file; its root link is ground", None,
                            default_text="**required** without [inverse]")
    muscles: Path | None = key("the muscle set", None, default_text="**required** without [inverse]")
    gravity: Vector3 = key("gravity, in ground", (0.0, 0.0, -9.81), unit="m/s²")
    physiological: bool = key("false: F̂_CE = F0 and F_PE = 0 (ideal force generators)", True)
    tendon: str = key('"rigid": the thesis\'s rigid tendons; "elastic": Thelen2003\'s elastic tendons, the fiber '
                      "lengths integrated with the motion from OpenSim's initial equilibrium and, with excitations, "
                      "each muscle's Thelen2003 activation dynamics (a thelen2003 muscle set, no fatigue, no "
                      "cardioid)", "rigid", choices=TENDONS)
    time: TimeSettings | None = key("the output frames", None, default_text="**required** without [inverse]")
    activations: ActivationSettings | None = key("the prescribed activations", None,
                                                 default_text="**required** without [inverse]")
    inverse: InverseRunSettings | None = key("a round trip: everything above from an inverse study and its results "
                                             "folder (then none of the keys above may be given)", None)
    initial: InitialStateSettings = key("the initial state", default_factory=InitialStateSettings)
    load: tuple[PointLoadSettings, ...] = key("constant point loads", ())
    integrator: IntegratorSettings = key("the integrator", default_factory=IntegratorSettings)
    fatigue: ForwardFatigueSettings = key("fatigue along the activations (a round trip: the inverse run's "
                                          "compartments)", default_factory=ForwardFatigueSettings)
    cardioid: CardioidSettings | None = key("the verification picture", None)
    scene: SceneSettings = key("extra shapes", default_factory=SceneSettings)

    def check(self) -> None:
        if self.inverse is None:
            for name in ("urdf", "muscles", "time", "activations"):
                if getattr(self, name) is None:
                    raise InputError("missing", item=name, fix=f"add '{name}' to the study file (or run a round "
                                                                "trip from an inverse study with [inverse])")
            return
        given = [name for name in FROM_THE_INVERSE_STUDY if name in self.document]
        if given:
            raise InputError("is the inverse study's in a round trip ([inverse])", item=given[0],
                             fix=f"remove '{given[0]}' (the run takes it from {self.inverse.study.name})")


# ---------------------------------------------------------------------------
# analysis = "isolated"
# ---------------------------------------------------------------------------

@dataclass(frozen=True, kw_only=True)
class IsolatedMuscleSettings:
    """The immobilised muscle (keys as in a muscle set's ``[[muscle]]``; checked as there)."""

    name: str = key("its name", "muscle")
    F0: float = key("maximum isometric force (> 0)", unit="N")
    L0: float = key("optimal fiber length", 1.0, unit="m")
    tendon_length: float = key("rigid tendon length", 0.0, unit="m")
    fiber_length: float | None = key("isometric at this length: F̂_CE = F_L(L)·F_V(0)/F0 (Eq. 2.7) instead of F0",
                                     None, unit="m", above=0.0)
    fiber_types: tuple[FiberType, ...] | None = key(
        "fiber types [{ name, share, F, R, LD, LR }, …], rates in 1/s (Table 4.1)", None, parse=fiber_types_from_spec,
        type_text="array of tables", default_text="**required** (or `fatigue`)")
    fatigue: tuple[FiberType, ...] | None = key("one fiber type { F, R, LD, LR } [1/s], instead of fiber_types",
                                                None, parse=fiber_types_from_spec, type_text="table")

    def check(self) -> None:
        check_name(self.name, file=None, item="name")
        if self.fiber_types is None and self.fatigue is None:
            raise InputError("missing: the isolated test needs fiber types", item="fiber_types",
                             fix="add fiber_types = [{ name, share, F, R, LD, LR }, …]")
        if self.fiber_types is not None and self.fatigue is not None:
            raise InputError("gives fiber_types and fatigue", fix="give one of them")

    @property
    def types(self) -> tuple[FiberType, ...]:
        return self.fiber_types if self.fiber_types is not None else self.fatigue


@dataclass(frozen=True, kw_only=True)
class TargetSettings:
    """The target force P(t) = F0·(mean + amplitude·g(2πt/period)), g a square wave (Eq. 4.1–4.2)."""

    mean: float = key("mean of P", unit="F0", minimum=0.0)
    amplitude: float = key("amplitude of P", 0.0, unit="F0")
    period: float = key("period of P", unit="s", above=0.0)

    def check(self) -> None:
        if self.mean - abs(self.amplitude) < 0:
            raise InputError(f"P dips below 0 (mean {self.mean} − |amplitude| {abs(self.amplitude)})",
                             fix="muscles only pull: keep |amplitude| <= mean")


@dataclass(frozen=True, kw_only=True)
class ShortfallSettings:
    """When the delivered force counts as short of the target."""

    tolerance: float = key("short: delivered < (1 − tolerance)·P", 0.01, minimum=0.0, below=1.0)
    min_duration: float = key("… for longer than this (so that the recruitment transient does not count)", 1.0,
                              unit="s", minimum=0.0)


@dataclass(frozen=True, kw_only=True)
class IsolatedSettings(StudySettings):
    """The isolated fatigue test: one immobilised muscle, cycles of isometric contractions (thesis §4.2,
    Table 4.1, Eq. 4.1, Figure 4.5): :mod:`pipeline.studies.isolated`."""

    muscle: IsolatedMuscleSettings = key("the muscle")
    target: TargetSettings = key("the target force")
    time: TimeSettings = key("the output frames; the last one is `end` (a shorter last step if need be)")
    fatigue: FatigueModelSettings = key("the fatigue model", default_factory=FatigueModelSettings)
    shortfall: ShortfallSettings = key("what counts as short", default_factory=ShortfallSettings)

    def check(self) -> None:
        if self.time.step is not None and self.time.step > self.time.end - self.time.start:
            raise InputError(f"{self.time.step} s is longer than the run ({self.time.end - self.time.start} s)",
                             item="time.step")


# ---------------------------------------------------------------------------
# Reading a study file
# ---------------------------------------------------------------------------

ANALYSES: dict[str, type] = dict(zip(ANALYSIS_NAMES, (IsolatedSettings, InverseSettings, ForwardSettings)))
"""The settings of each ``analysis``."""

AnySettings = IsolatedSettings | InverseSettings | ForwardSettings


PREAMBLE = """# Study files: every key

A study file is a TOML file; `python -m pipeline run STUDY.toml --out DIR` runs it. Its `analysis` key
says which analysis it is and so which keys it may have; paths are relative to the study file's folder.
A key that is not listed here, a value of the wrong type or outside its bounds is refused with one line
naming the file and the key (and, for a misspelt key, the nearest valid one).

This page is generated from the declarations in `pipeline/studies/settings.py`; after changing them, run

    python -m pipeline.studies docs/study_files.md

(`tests/test_study_files.py` fails while the page is out of date). The shipped studies are examples:
`robots/single_muscle/fatigue_cycles.toml` (isolated), `robots/upper_limb/hold_150N.toml` and
`robots/lower_limb/walk.toml` (inverse), `robots/verification_rig/cardioid.toml` (forward)."""


def reference_page() -> str:
    """``docs/study_files.md``: every key of every analysis."""
    return reference(ANALYSES, PREAMBLE)

