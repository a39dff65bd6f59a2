"""Summaries from logs: falls, gait frequency, speed, attitude bands."""

from __future__ import annotations

import math

import numpy as np

from .core.amplitudes import speed_from_hip_amplitude
from .core.trigger import CAUSES
from .frames import GRAVITY, LATERAL_AXIS
from .core.compiled import compiled
from .systems.sensing import _rpy_jit, rpy_series


def _lowest_point(q, p, half_size):
    """torso_lowest_point on arrays (compiled: the fall monitor's check)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    n2 = w * w + x * x + y * y + z * z
    r0 = 2.0 * (x * z - w * y) / n2
    r1 = 2.0 * (y * z + w * x) / n2
    r2 = 1.0 - 2.0 * (x * x + y * y) / n2
    return p[2] - (abs(r0) * half_size[0] + abs(r1) * half_size[1] + abs(r2) * half_size[2])


_lowest_point = compiled(_lowest_point)


def torso_lowest_point(quat_wxyz, position, half_size) -> float:
    """Height (m) of the torso box's lowest corner: z - |R[2, :]| . half_size,
    with the third row of the rotation matrix of the (normalised) quaternion
    in closed form."""
    return float(_lowest_point(_floats(quat_wxyz), _floats(position), _floats(half_size)))


def _floats(v):
    return np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1))


def fall_reasons(angle_deg: float) -> tuple:
    """Every reason fall_check can give, in a fixed order (the fall monitor
    stores a reason by its place here)."""
    return ("non-finite state", f"|roll| over {angle_deg:g} deg",
            f"|pitch| over {angle_deg:g} deg", "torso touched the ground")


def fall_code(q, p, half_size, angle_deg, clearance):
    """fall_check's reason as its place in fall_reasons plus one (0: no
    fall), on arrays, compiled (the fall monitor's check)."""
    for i in range(4):
        if not math.isfinite(q[i]):
            return 1
    for i in range(3):
        if not math.isfinite(p[i]):
            return 1
    roll, pitch, _ = _rpy_jit(q[0], q[1], q[2], q[3])
    lim = math.radians(angle_deg)
    if abs(roll) > lim:
        return 2
    if abs(pitch) > lim:
        return 3
    if _lowest_point(q, p, half_size) < clearance:
        return 4
    return 0


fall_code = compiled(fall_code)


def fall_check(quat_wxyz, position, half_size, angle_deg, clearance):
    """The reason the robot counts as fallen, or None.

    "Fell" means |roll| or |pitch| over ``angle_deg`` or the torso touching
    the ground (lowest corner below ``clearance``): fall_code, by name.
    """
    code = fall_code(_floats(quat_wxyz), _floats(position), _floats(half_size),
                     float(angle_deg), float(clearance))
    return fall_reasons(angle_deg)[code - 1] if code else None


def upward_zero_crossings(t, s):
    """Times where s crosses zero upwards (linear interpolation)."""
    s = np.asarray(s)
    i = np.where((s[:-1] < 0.0) & (s[1:] >= 0.0))[0]
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


def _band(values_deg):
    if len(values_deg) == 0:
        return [None, None]
    return [float(np.min(values_deg)), float(np.max(values_deg))]


def peak_joint_speed(plant, model, x: np.ndarray) -> tuple:
    """(joint, ratio): the actuated joint whose |velocity| reached the
    largest fraction of its rated speed (the URDF's velocity limit) over the
    state samples ``x`` (Drake's state layout, one column per sample), and
    that fraction. Neither engine limits a joint's speed, so a ratio over 1
    is a motion the robot's motors are not rated for (whether driven by the
    controller or back-driven by an impact). (None, None) without samples."""
    if x.shape[1] == 0:
        return None, None
    nq = plant.num_positions()
    best = (None, -1.0)
    for a in plant.GetJointActuatorIndices(model):
        joint = plant.get_joint_actuator(a).joint()
        rated = float(joint.velocity_upper_limits()[0])
        if not math.isfinite(rated) or rated <= 0.0:
            continue
        ratio = float(np.max(np.abs(x[nq + joint.velocity_start()]))) / rated
        if ratio > best[1]:
            best = (joint.name(), ratio)
    return best if best[0] is not None else (None, None)


def summarize(built, logs, *, wall_time, end_time, fall, diverged, stopped_on=None,
              start_time: float = 0.0, compile_time: float = 0.0) -> dict:
    """The run's JSON summary (docs/USAGE.md lists every key). ``stopped_on``:
    the outcome that ended the run early (simulation.stop_on_outcome);
    ``start_time``: where the timed simulation started (a reused prefix's
    end, else 0); ``compile_time``: the part of ``wall_time`` spent
    compiling kernels (s), which the real-time factor leaves out."""
    scenario = built.scenario
    sim = scenario.simulation
    t, x = logs["plant_state"]
    plant = built.plant
    torso = plant.GetBodyByName("torso", built.model)
    iq = torso.floating_positions_start()
    tr, rpy = logs["rpy"]
    tf, acc_f = logs["lateral_acc_filtered"]
    steady = t >= sim.settle_time
    # The judged window: after the start-up transient, or from an earlier push.
    t_judged = min(sim.settle_time, scenario.push.start) if scenario.push.enabled \
        else sim.settle_time
    steady_r = tr >= t_judged
    steady_f = tf >= t_judged

    # Gait frequency from the measured LF hip joint angle.
    hip = x[built.index.position[("lf", "hip")], :]
    crossings = upward_zero_crossings(t[steady], hip[steady])
    gait_frequency = (float((len(crossings) - 1) / (crossings[-1] - crossings[0]))
                      if len(crossings) >= 3 else None)

    # Forward speed of the torso along its initial heading after the transient.
    forward_speed = None
    if steady.sum() > 10:
        p = x[iq + 4:iq + 7, :][:, steady]
        ts = t[steady]
        yaw0 = rpy[2, steady_r][0]
        heading = np.array([math.cos(yaw0), math.sin(yaw0)])
        forward_speed = float(heading @ (p[:2, -1] - p[:2, 0]) / (ts[-1] - ts[0]))

    peak_joint, peak_ratio = peak_joint_speed(plant, built.model, x[:, t >= t_judged])

    mapping = built.blocks["joint_mapping"]
    expected_speed = speed_from_hip_amplitude(
        mapping.hip_amplitude0, scenario.cpg.gait_period, built.geometry.hip_to_foot)
    yaw = np.unwrap(rpy[2])
    sim_time = float(end_time)
    summary = dict(
        engine=sim.engine,
        robot=scenario.robot.model,
        fell=fall["time"] is not None,
        fall_time=fall["time"],
        fall_reason=fall["reason"],
        diverged=diverged is not None,
        diverged_reason=diverged,
        sim_time=sim_time,
        requested_sim_time=sim.sim_time,
        stopped_on_outcome=stopped_on,
        wall_time=float(wall_time),
        compile_time=float(compile_time),
        simulated_from=float(start_time),
        real_time_factor=(float((sim_time - start_time) / (wall_time - compile_time))
                          if wall_time - compile_time > 0 else None),
        gait_frequency_hz=gait_frequency,
        configured_gait_frequency_hz=1.0 / scenario.cpg.gait_period,
        forward_speed=forward_speed,
        expected_forward_speed=float(expected_speed),
        hip_amplitude_rad=float(mapping.hip_amplitude0),
        peak_filtered_lateral_acc=(float(np.max(np.abs(acc_f[0, steady_f])))
                                   if steady_f.any() else None),
        roll_deg=_band(np.degrees(rpy[0, steady_r])),
        pitch_deg=_band(np.degrees(rpy[1, steady_r])),
        yaw_drift_deg=float(np.degrees(yaw[-1] - yaw[0])) if yaw.size else None,
        settle_time=sim.settle_time,
        time_step=scenario.plant_config.time_step,
        contact_approximation=scenario.plant_config.discrete_contact_approximation,
        reflex_enabled=scenario.reflex.enabled,
        strategy=scenario.reflex.strategy if scenario.reflex.enabled else None,
        peak_joint_speed_ratio=peak_ratio,
        peak_joint_speed_joint=peak_joint,
    )
    if scenario.push.enabled:
        p = scenario.push
        summary.update(push_force=p.magnitude, push_start=p.start,
                       push_duration=p.duration, push_direction_deg=p.direction_deg,
                       push_impulse=p.impulse, push_point=p.point,
                       push_g=p.magnitude / (built.geometry.total_mass * GRAVITY))
        if p.point == "side":
            summary["push_height_m"] = p.height
        # How far the push carried the robot sideways: a push at the CoG
        # above the feet's friction (mu m g) slides the robot rather than
        # tipping it, so a large push can be withstood by sliding.
        lateral = LATERAL_AXIS @ x[iq + 4:iq + 7]     # torso origin, positive right
        k0 = min(np.searchsorted(t, p.start), len(t) - 1)
        summary["lateral_travel_m"] = float(lateral[-1] - lateral[k0])
        summary.update(reflex_summary(built, logs, summary))
    elif scenario.reflex.enabled:
        extra = reflex_summary(built, logs, summary)
        for key in ("acc_threshold", "reflex_on_time", "reflex_off_time", "reflex_firings",
                    "reflex_active_at_end", "lateral_steps"):
            summary[key] = extra[key]
    return summary


def recovery_verdict_at(built, logs, t: float) -> tuple:
    """(recovered, note) of a run whose logs end at ``t``, judged there by
    the rule the summary applies at a run's end (recovery_verdict over the
    last recovery_window): what stop_on_outcome ends a run by and what
    ``live`` judges a push by."""
    summary = dict(fell=False, diverged=False, sim_time=t, requested_sim_time=t)
    out = reflex_summary(built, logs, summary)
    return out["recovered"], out["recovery_note"]


def outcome(summary: dict) -> str:
    """A run's outcome in one word: 'error' (it could not be simulated),
    'diverged', 'fell', 'recovered', or 'upright' (standing, not recovered)."""
    if summary.get("error"):
        return "error"
    if summary.get("diverged"):
        return "diverged"
    if summary.get("fell"):
        return "fell"
    return "recovered" if summary.get("recovered") else "upright"


def _first_finite(values):
    finite = values[np.isfinite(values)]
    return float(finite[0]) if finite.size else None


def reflex_summary(built, logs, summary) -> dict:
    """Push and reflex keys of the summary (see docs/USAGE.md): the reflex's
    trigger, on/off times and lateral steps, and ``recovered``."""
    scenario = built.scenario
    sim = scenario.simulation
    t_r, rpy = logs["rpy"]
    t_f, acc_f = logs["lateral_acc_filtered"]
    push = scenario.push
    out = {}
    active_end = False
    reflex_on = reflex_off = None
    steps = 0
    firings = 0
    if "reflex_state" in logs:
        t_s, rs = logs["reflex_state"]
        active = rs[0] > 0.5
        active_end = bool(active[-1]) if active.size else False
        on_edges = np.where(active[1:] & ~active[:-1])[0] + 1
        off_edges = np.where(~active[1:] & active[:-1])[0] + 1
        firings = int(len(on_edges) + (1 if active.size and active[0] else 0))
        reflex_on = _first_finite(rs[2, on_edges]) if len(on_edges) else None
        if reflex_on is not None and not active_end and len(off_edges):
            reflex_off = float(rs[3, off_edges[-1]])
        # Lateral steps: touchdowns (hip y from swing to stance) while the
        # reflex is active of feet displaced sideways by more than 2 cm.
        t_y, y = logs["cpg_y"]
        t_x, x = logs["plant_state"]
        lm = np.array([built.geometry.legs[leg].lateral_foot_offset(
            x[built.index.position[(leg, "lm")]]) for leg in ("lf", "rf", "rh", "lh")])
        for i in range(4):
            td = np.where((y[i, :-1] <= 0) & (y[i, 1:] > 0))[0] + 1
            for k in td:
                j = min(np.searchsorted(t_x, t_y[k]), len(t_x) - 1)
                js = min(np.searchsorted(t_s, t_y[k]), len(t_s) - 1)
                if active[js] and abs(lm[i, j]) > 0.02:
                    steps += 1
    out["reflex_fired_by"] = None
    if "reflex_cause" in logs and reflex_on is not None:
        t_c, cause = logs["reflex_cause"]
        # The first sample that shows the firing at reflex_on_time.
        k = np.where((t_c >= reflex_on) & (cause[0] > 0))[0]
        out["reflex_fired_by"] = CAUSES.get(int(cause[0, k[0]])) if len(k) else None
    trigger = built.blocks.get("reflex_trigger")
    out["acc_threshold"] = trigger.acc_threshold if trigger is not None else None
    out["reflex_on_time"] = reflex_on
    out["reflex_off_time"] = reflex_off
    out["reflex_firings"] = firings
    out["reflex_active_at_end"] = active_end
    out["lateral_steps"] = steps
    # Recovered: upright, stepping over, attitude back in the trot's band.
    window = t_r >= (t_r[-1] - sim.recovery_window) if t_r.size else t_r
    calm = (t_f >= (t_f[-1] - sim.recovery_window)) if t_f.size else t_f
    # A run ended early by its recovery (stop_on_outcome) is judged there.
    ran_long_enough = (summary["sim_time"] >= summary["requested_sim_time"] - 1e-9
                       or summary.get("stopped_on_outcome") == "recovered")
    # On a tilted ground the trot's band is about the ground: the torso's
    # roll and pitch in the ground's frame, whatever its heading.
    if scenario.ground.slope_deg != 0.0 and window.any():
        roll_g, pitch_g = ground_relative_attitude(built, logs, t_r[window])
    else:
        roll_g, pitch_g = rpy[0, window], rpy[1, window]
    upright_band = bool(
        window.any()
        and np.max(np.abs(np.degrees(roll_g))) <= sim.recovery_roll_deg
        and np.max(np.abs(np.degrees(pitch_g))) <= sim.recovery_pitch_deg)
    quiet = bool(calm.any() and np.max(np.abs(acc_f[0, calm])) <= scenario.reflex.acc_threshold)
    out["recovered"], out["recovery_note"] = recovery_verdict(
        fell=summary["fell"], diverged=summary["diverged"], ran_long_enough=ran_long_enough,
        active_end=active_end, upright_band=upright_band, quiet=quiet,
        end_time=summary["sim_time"], window=sim.recovery_window,
        disturbance_end=max(push.start + push.duration if push.enabled else 0.0,
                            reflex_off or 0.0),
        reflex_released=reflex_off is not None)
    return out


def ground_relative_attitude(built, logs, times) -> tuple:
    """(roll, pitch) (rad, arrays) of the torso in the ground's frame
    (systems.model.ground_frame: tilted by ground.slope_deg about world x)
    at the plant-state samples nearest ``times``: on a slope a torso
    standing on the ground at any heading reads 0, 0."""
    from .core.kinematics import quaternion_matrix
    from .systems.model import ground_frame
    t, x = logs["plant_state"]
    iq = built.plant.GetBodyByName("torso", built.model).floating_positions_start()
    k = np.searchsorted(t, times).clip(0, len(t) - 1)
    R_WG = ground_frame(built.scenario).rotation().matrix()
    roll, pitch = np.empty(len(k)), np.empty(len(k))
    for n, j in enumerate(k):
        R = R_WG.T @ quaternion_matrix(np.ascontiguousarray(x[iq:iq + 4, j]))
        roll[n] = math.atan2(R[2, 1], R[2, 2])
        pitch[n] = -math.asin(max(-1.0, min(1.0, R[2, 0])))
    return roll, pitch


def recovery_verdict(*, fell, diverged, ran_long_enough, active_end, upright_band, quiet,
                     end_time, window, disturbance_end, reflex_released):
    """(recovered, note). A fall, a divergence or a run stopped early is not
    recovered. A run too short to judge is neither: ``recovered`` is None and
    the note says why (the reflex still stepping at the end, or less than
    ``window`` seconds between the end of the push, or of the reflex, and
    the end of the run). Otherwise recovered means the attitude band and a
    calm filtered acceleration over the last ``window`` seconds."""
    if fell or diverged or not ran_long_enough:
        return False, None
    if active_end:
        return None, f"the reflex was still stepping when the run ended at {end_time:.2f} s"
    after = end_time - disturbance_end
    if after < window - 1e-9:
        what = "the reflex ends" if reflex_released else "the push ends"
        return None, (f"needs {window:g} s after {what}; the run ended "
                      f"{max(after, 0.0):.2f} s after")
    return bool(upright_band and quiet), None


def estimation_errors(result, window=None) -> dict:
    """The onboard estimate against the truth in a run (``result``: a
    simulate RunResult with sensing.mode onboard), after 0.5 s or over
    ``window`` (t0, t1): rms and max errors of roll, pitch, yaw (deg), the
    torso velocity along each world axis (m/s) and its height (m); each
    foot's estimated loaded fraction; how often leg odometry was accepted."""
    from .core.estimator import ESTIMATOR_LAYOUT as L
    t, x = result.logs["plant_state"]
    tm, m = result.logs["estimator_memory"]
    plant, model = result.built.plant, result.built.model
    torso = plant.GetBodyByName("torso", model)
    iq = torso.floating_positions_start()
    iv = plant.num_positions() + torso.floating_velocities_start_in_v()
    k = np.searchsorted(t, tm).clip(0, len(t) - 1)
    sel = tm > 0.5 if window is None else (tm >= window[0]) & (tm < window[1])
    true_rpy = rpy_series(x[iq:iq + 4, k[sel]]).T
    est_rpy = rpy_series(m[L.quaternion][:, sel]).T
    out = {}
    for i, name in enumerate(("roll_deg", "pitch_deg", "yaw_deg")):
        e = np.degrees(est_rpy[:, i] - true_rpy[:, i])
        out[name] = dict(rms=float(np.sqrt(np.mean(e ** 2))), max=float(np.max(np.abs(e))))
    for i, axis in enumerate("xyz"):
        e = m[L.velocity][i, sel] - x[iv + 3 + i, k[sel]]
        out[f"velocity_{axis}_mps"] = dict(rms=float(np.sqrt(np.mean(e ** 2))),
                                           max=float(np.max(np.abs(e))))
    e = m[L.position][2, sel] - x[iq + 6, k[sel]]
    out["height_m"] = dict(rms=float(np.sqrt(np.mean(e ** 2))), max=float(np.max(np.abs(e))))
    out["loaded_fraction"] = [float(v) for v in m[L.loaded][:, sel].mean(axis=1)]
    out["odometry_accepted_fraction"] = float(m[L.odometry_used][0, sel].mean())
    return out
