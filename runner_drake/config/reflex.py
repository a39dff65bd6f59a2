"""The reflex's sections: the strategy, the paper's rules (``reflex.paper``),
the fast trigger, the widening foothold, the brace, the crouch, the amplitudes."""

import dataclasses
from dataclasses import dataclass, field

from ..errors import ConfigError
from .fields import _Section, _param

STRATEGIES = ("paper", "paper_literal", "widen", "brace")
#: The default strategy's changes the paper's planner can run too
#: (reflex.paper_additions; the fast trigger is reflex.trigger, the LM drive
#: reflex.lm_drive).
PAPER_ADDITIONS = ("crouch", "widen", "plant_yield")
LM_DRIVES = ("lead_screw", "compliant")
#: How the compliant drive's boost scales the in-plant PD's damping
#: (reflex.widen.lm_damping).
LM_DAMPINGS = ("boost", "ratio")
#: The strategies that run the paper's planner (core/planner/paper.py).
PAPER_STRATEGIES = ("paper", "paper_literal")
TRIGGERS = ("paper", "fast")


@dataclass
class PaperConfig(_Section):
    """How the ``paper`` strategy reads the paper where the text leaves room.

    Each field is one element of the paper's controller; its default is
    the reading of the text, its other value the literal rule the equations
    alone give (``paper_literal`` uses all of those; docs/PAPER.md).
    """
    release: str = _param("zero_crossing", choices=("zero_crossing", "relax"), doc=(
        "how stepping ends. 'zero_crossing' (Section IV-B: 'the calculation of "
        "the knee and hip joint amplitude is executed when the joint rotative "
        "angle is 0, likewise, the alteration of step length ... should be "
        "executed under the same condition'): each "
        "leg's LM amplitude returns to 0 at its next zero crossing and the LM "
        "oscillators run until every amplitude is 0, then rest; 'relax': the "
        "LM oscillators relax to rest at cpg.lm_rest_rate as soon as the "
        "reflex ends"))
    threshold: str = _param("auto", choices=("auto", "fixed"), doc=(
        "the trigger threshold. 'auto' (Section V-C: 'the acceleration is kept "
        "within 2000mm/s^2, so the threshold is set as 2500mm/s^2'): the "
        "settled trot's largest filtered lateral acceleration times "
        "threshold_scale, measured by a trot of the same scenario without a "
        "push; the trigger is armed from simulation.settle_time. 'fixed': "
        "reflex.acc_threshold"))
    threshold_scale: float = _param(1.25, lo=1.0, hi=10.0, doc=(
        "'auto' threshold over the trot's largest filtered acceleration; the "
        "paper: 2500 / 2000 mm/s^2"))
    threshold_window: float = _param(2.4, lo=0.1, hi=60.0, doc=(
        "how long the 'auto' threshold's trot is watched after "
        "simulation.settle_time (s): four gait cycles"))
    stance: str = _param("hold", choices=("hold", "sweep"), doc=(
        "what a loaded leg does with the LM signal. 'hold' (Section II-B: 'the "
        "swing phase of lateral trot must be consistent with that of the "
        "longitudinal trot to prevent the legs in stance swing from receiving "
        "the laterally moving signal'): a stance leg keeps the lateral position it landed with, a "
        "swing leg moves from where it lifted off to its planned foothold "
        "along its LM oscillator's half wave; 'sweep': every leg follows "
        "A x of its LM oscillator, so the loaded legs sweep back at ground level"))
    foothold: str = _param("diagonal", choices=("diagonal", "lateral"), doc=(
        "the pendulum of Eqs. 16-19. 'diagonal' (Section IV-B: 'the swinging "
        "plane is perpendicular to line fixed by the supporting legs' and 'With "
        "coordinate transformation, we can obtain the foothold in x "
        "direction'): the CoG, its velocity and the ZMP are taken along the "
        "horizontal normal of the stance diagonal, the capture offset found "
        "there is turned into a lateral step by dividing by the normal's "
        "lateral component; 'lateral': the pendulum on the lateral axis"))
    lead_screw_gain: float = _param(10.0, lo=1.0, hi=20.0, doc=(
        "the LM drive's stiffness over the trot's compliant in-plant PD "
        "(Section II-A: 'The screw 2 transforms the rotational motion of the "
        "motor 1 into the linear motion of the sliding table 3'; a lead screw "
        "is read as not back-drivable, the factor itself is this package's "
        "choice); 1 is the compliant PD"))


#: The literal rule: the PaperConfig values ``paper_literal`` runs with.
PAPER_LITERAL = dict(release="relax", threshold="fixed", stance="sweep", foothold="lateral",
                     lead_screw_gain=1.0)


@dataclass
class FastTriggerConfig(_Section):
    """The 'fast' trigger's extra conditions (reflex.trigger: fast): fire on
    the lateral CoM speed or a lasting unfiltered acceleration too, and
    release only once the body is calm."""
    speed_threshold: float = _param(0.25, lo=0.0, doc=(
        "also fire when |lateral CoM speed| exceeds this (m/s); 0 disables"))
    raw_acc_threshold: float = _param(6.0, lo=0.0, doc=(
        "also fire when the unfiltered lateral acceleration exceeds this "
        "(m/s^2); 0 disables (the paper filters first). The normal trot stays "
        "under about 3.7 m/s^2 unfiltered"))
    raw_acc_time: float = _param(0.005, lo=0.0, hi=0.1, doc=(
        "the unfiltered acceleration must stay over raw_acc_threshold, with "
        "one sign, this long (s): a push lasts, a foot impact is a spike of a "
        "few ms"))
    release_speed: float = _param(0.25, lo=0.0, doc=(
        "stepping ends only once |lateral CoM speed| is also below this (m/s)"))
    release_roll_deg: float = _param(4.0, lo=0.0, hi=90.0, lo_open=True, doc=(
        "stepping ends only once |roll - ground roll| is also below this (deg): "
        "the torso's roll about the ground's tilt the stance feet give"))
    ground_tilt_time: float = _param(1.0, lo=0.0, hi=60.0, doc=(
        "time constant (s) of the low-pass filter on the ground roll the "
        "stance feet give (held while the reflex is active); 0 measures the "
        "release band about level"))
    refractory_time: float = _param(1.2, lo=0.0, doc=(
        "after a release the speed and unfiltered-acceleration conditions "
        "rest this long (s), so the rebound of a recovery does not re-fire "
        "them; the filtered-acceleration condition always works"))


@dataclass
class WidenConfig(_Section):
    """How the improved strategies ('widen' and 'brace') spread the
    push-side feet."""
    spread_speed: float = _param(4.0, lo=0.0, lo_open=True, doc=(
        "foot speed (m/s) of the outward move"))
    return_speed: float = _param(0.5, lo=0.0, lo_open=True, doc=(
        "foot speed (m/s) at which spread feet return, during their swing only"))
    fraction: float = _param(1.0, lo=0.0, hi=1.0, doc=(
        "fraction of the foot reach the feet spread to"))
    lm_gain_boost: float = _param(5.0, lo=1.0, hi=10.0, doc=(
        "while the reflex is active the LM joints track this many times "
        "stiffer than the trot's compliant in-plant PD"))
    lm_damping: str = _param("boost", choices=LM_DAMPINGS, doc=(
        "how the boost scales the in-plant PD's damping: 'boost' by "
        "lm_gain_boost, as its stiffness (the damping ratio grows sqrt(boost) "
        "times: the foot creeps to its target), 'ratio' by sqrt(lm_gain_boost), "
        "which keeps the in-plant PD's damping ratio (compliant LM drive only)"))


@dataclass
class BraceConfig(_Section):
    """The 'brace' strategy's planted legs and yielding LM joints."""
    yield_gain: float = _param(0.8, lo=0.0, hi=2.0, doc=(
        "fraction of the roll-balance force limit m g r / z the LM joints may "
        "brake with"))
    hold_stance: bool = _param(True, doc=(
        "a push-side leg in stance when the reflex fires stays planted (does "
        "not lift to step out) until the reflex ends"))
    hold_all: bool = _param(False, doc=(
        "put all four feet down (the gait stops while the reflex is active), "
        "not only the push-side ones"))
    stiff_when_wide: bool = _param(True, doc="a planted wide push-side leg stops yielding")
    hold_reach: float = _param(1.0, lo=0.0, hi=1.0, doc=(
        "a swinging push-side foot is put down once it is this fraction of the "
        "way out"))
    hold_time: float = _param(0.02, lo=0.0, doc=(
        "time (s) in which a push-side swing leg is put down and stopped"))


@dataclass
class CrouchConfig(_Section):
    """The improved strategies' crouch: while stepping, lower the body with
    the feet kept under the hips (two-link inverse kinematics of each leg).
    A lower CoM shortens the push's roll lever and raises the energy needed
    to tip over the spread feet. The 'paper' strategy never crouches."""
    depth: float = _param(0.10, lo=0.0, hi=0.15, doc="how far (m); 0 disables")
    speed: float = _param(2.0, lo=0.0, lo_open=True, doc=(
        "how fast the body is lowered once the reflex fires (m/s)"))
    rise_speed: float = _param(0.2, lo=0.0, lo_open=True, doc=(
        "how fast it rises back after the stepping ends (m/s)"))


@dataclass
class AmplitudeConfig(_Section):
    """How the improved strategies apply Eqs. 9-13 (the 'paper' strategy
    always uses them as written)."""
    adapt_hip: bool = _param(False, doc=(
        "apply the hip amplitude minimum of Eqs. 9-10"))
    max_knee_lift: float = _param(0.05, lo=0.0, hi=0.3, doc=(
        "cap on the extra lift h_c of Eq. 11 (m), 0 = no cap; with a measured "
        "roll acceleration Eq. 11 asks for tens of cm"))


@dataclass
class ReflexConfig(_Section):
    """The lateral-impact reflex (paper Sections III-IV).

    ``enabled: false`` is the 4-oscillator trot network alone. The default
    strategy and trigger are this package's improvement; ``strategy: paper``
    with ``trigger: paper`` is the paper's controller as written
    (docs/PAPER.md). The sections hold what belongs to one part: ``fast``
    the fast trigger, ``widen`` the feet spreading of 'widen' and 'brace',
    ``brace`` the planted legs and yield of 'brace', ``crouch`` and
    ``amplitudes`` the improved strategies' crouch and Eqs. 9-13.
    """
    enabled: bool = _param(True, doc="the lateral stepping reflex on or off")
    strategy: str = _param("brace", choices=STRATEGIES, doc=(
        "how the LM joints step: 'paper' (the swing legs step toward the push "
        "in phase with the trot, by the LIPM planner's step, read as "
        "reflex.paper says), 'paper_literal' (the same with the literal rule: "
        "every reflex.paper element at its literal value), 'widen' (each "
        "push-side foot spreads outward while it swings, no LM oscillation), "
        "'brace' (widen, "
        "and the push-side legs stop swinging: both push-side feet down, the "
        "far-side legs trot on)"))
    trigger: str = _param("strategy", choices=("strategy",) + TRIGGERS, doc=(
        "'paper': fire on the filtered lateral acceleration alone (Section "
        "V-C); 'fast': also on the lateral CoM speed and the unfiltered "
        "acceleration (reflex.fast); 'strategy': the strategy's own, 'paper' "
        "for paper and paper_literal, 'fast' for widen and brace"))
    lm_drive: str = _param("strategy", choices=("strategy",) + LM_DRIVES, doc=(
        "how stiff the LM joints track: 'lead_screw' reflex.paper.lead_screw_gain "
        "times the in-plant PD, always (a screw is not back-drivable); "
        "'compliant' the in-plant PD, reflex.widen.lm_gain_boost times stiffer "
        "while stepping; 'strategy' the strategy's own: lead_screw for paper and "
        "paper_literal, compliant for widen and brace"))
    paper_additions: list[str] = _param([], choices=PAPER_ADDITIONS, doc=(
        "the default strategy's changes run by the paper's planner (paper and "
        "paper_literal only; runner-drake ablation --from paper --add): 'crouch' "
        "the body lowers by reflex.crouch while stepping; 'widen' each push-side "
        "swing leg steps out to reflex.widen.fraction of its reach and the "
        "far-side legs stay, in place of the LIPM step; 'plant_yield' the brace "
        "strategy's planted push-side legs and yielding loaded LM joints "
        "(reflex.brace)"))
    acc_threshold: float = _param(2.5, lo=0.0, lo_open=True, doc=(
        "fire when |filtered lateral acceleration| exceeds this (m/s^2); "
        "paper: 2500 mm/s^2 (the 'paper' strategy measures its own: "
        "reflex.paper.threshold)"))
    min_active_time: float = _param(0.0, lo=0.0, doc=(
        "stepping lasts at least this long after firing (s); the paper: 0"))
    arm_time: float = _param(0.0, lo=0.0, doc=(
        "the trigger fires only from this simulated time on (s): 0 arms it at "
        "once; a robot whose start-up from standing shakes it past the "
        "thresholds arms it once the trot has settled (with "
        "reflex.paper.threshold = 'auto' it is armed from simulation.settle_time "
        "at the earliest)"))
    slide_travel: float = _param(0.03, lo=0.0, hi=0.1, lo_open=True, doc=(
        "LM slide travel x_L limit (m); with Eq. 1 the foot reach is 5.5 x_L "
        "(fore) and 6.08 x_L (hind); checked against the URDF joint range"))
    com_height: float = _param(0.0, lo=0.0, hi=2.0, doc=(
        "LIPM height z_g (m); 0 means the model's standing CoM height"))
    paper: PaperConfig = field(default_factory=PaperConfig)
    fast: FastTriggerConfig = field(default_factory=FastTriggerConfig)
    widen: WidenConfig = field(default_factory=WidenConfig)
    brace: BraceConfig = field(default_factory=BraceConfig)
    crouch: CrouchConfig = field(default_factory=CrouchConfig)
    amplitudes: AmplitudeConfig = field(default_factory=AmplitudeConfig)

    @property
    def paper_planner(self) -> bool:
        """Whether the strategy runs the paper's planner (paper, paper_literal)."""
        return self.strategy in PAPER_STRATEGIES

    @property
    def lm_drive_rule(self) -> str:
        """The LM drive that runs: ``lm_drive``, or the strategy's own."""
        if self.lm_drive != "strategy":
            return self.lm_drive
        return "lead_screw" if self.paper_planner else "compliant"

    @property
    def lm_damping_exponent(self) -> float:
        """e in the joint map's LM tracking v_d <- v + G^e (v_d - v): 0.5 for
        the compliant drive with widen.lm_damping 'ratio', else 1."""
        if self.enabled and self.lm_drive_rule == "compliant" and self.widen.lm_damping == "ratio":
            return 0.5
        return 1.0

    @property
    def trigger_rule(self) -> str:
        """The trigger that runs: ``trigger``, or the strategy's own."""
        if self.trigger != "strategy":
            return self.trigger
        return "paper" if self.paper_planner else "fast"

    @property
    def paper_rules(self) -> "PaperConfig":
        """The reading of the paper the planner and trigger run:
        ``paper``'s section, or the literal rule for ``paper_literal``."""
        if self.strategy == "paper_literal":
            return dataclasses.replace(self.paper, **PAPER_LITERAL)
        return self.paper

    @property
    def auto_threshold(self) -> bool:
        """Whether the trigger threshold is measured on the trot (and the
        trigger armed only from simulation.settle_time)."""
        return self.strategy == "paper" and self.paper.threshold == "auto"

    def check(self) -> None:
        if self.paper_additions and not self.paper_planner:
            raise ConfigError(
                f"reflex.paper_additions = {self.paper_additions!r} cannot take effect with "
                f"reflex.strategy = {self.strategy!r}: it adds to the paper's planner "
                "(strategy paper or paper_literal)")
        if self.widen.lm_damping != "boost" and self.lm_drive_rule != "compliant":
            raise ConfigError(
                f"reflex.widen.lm_damping = {self.widen.lm_damping!r} cannot take effect "
                f"with the {self.lm_drive_rule} LM drive (reflex.strategy = "
                f"{self.strategy!r}, reflex.lm_drive = {self.lm_drive!r}): it scales the "
                "compliant drive's boost; set reflex.lm_drive = 'compliant'")
        if len(set(self.paper_additions)) != len(self.paper_additions):
            raise ConfigError(f"reflex.paper_additions = {self.paper_additions!r} names a "
                              "change twice")
        if self.strategy == "paper_literal":
            # A value other than the default and the literal one is a choice
            # the literal rule would silently ignore.
            default = PaperConfig()
            changed = [f.name for f in dataclasses.fields(PaperConfig)
                       if getattr(self.paper, f.name) != getattr(default, f.name)
                       and getattr(self.paper, f.name) != PAPER_LITERAL.get(f.name, object())]
            if changed:
                raise ConfigError(
                    f"reflex.paper.{changed[0]} cannot take effect with reflex.strategy "
                    "= 'paper_literal' (the literal rule fixes every reflex.paper "
                    "element): use reflex.strategy = 'paper'")
