"""A replay's errors against its run and its verdict: one definition for every replay
mode (mjfinger.dynamics.replay's exact modes, mjfinger.dynamics.tracking).

`run` is the run a replay reads (mjfinger.dynamics.replay._RunFrames: q_ref [rad]
(T, 4), tip_ref [N] (T, 3), the frames.csv columns as `frames`)."""

from __future__ import annotations

import numpy as np

from mjfinger import JOINTS


def error_stats(run, q_out: np.ndarray, tip_out: np.ndarray, fb: np.ndarray) -> dict:
    """A replay's errors against the run (summary.json "replay": rms_deg, max_deg,
    per_joint_max_deg, tip_force_rms_N, tip_force_max_N, feedback_rms_Nm, feedback_max_Nm,
    feedback_max_relative of the largest MP moment) over the frames that hold a state:
    q_out [rad] (T, 4) and tip_out [N] (T, 3) are nan from a divergence on. fb [N m] (n, 4):
    the feedback at the frames or at every step, its nan rows dropped."""
    err = np.degrees(q_out - run.q_ref)
    ferr = np.linalg.norm(tip_out - run.tip_ref, axis=1)
    held = np.all(np.isfinite(err), axis=1) & np.isfinite(ferr)  # frame 0 is the run's own state: always held
    err, ferr, fb = err[held], ferr[held], fb[np.all(np.isfinite(fb), axis=1)]
    tau_scale = max(float(np.max(np.abs(run.frames["tau_mp_flex_Nm"]))), 1e-12)
    return {
        "rms_deg": float(np.sqrt(np.mean(err**2))), "max_deg": float(np.max(np.abs(err))),
        "per_joint_max_deg": {j: float(np.max(np.abs(err[:, i]))) for i, j in enumerate(JOINTS)},
        "tip_force_rms_N": float(np.sqrt(np.mean(ferr**2))), "tip_force_max_N": float(np.max(ferr)),
        "feedback_rms_Nm": float(np.sqrt(np.mean(fb**2))), "feedback_max_Nm": float(np.max(np.abs(fb))),
        "feedback_max_relative": float(np.max(np.abs(fb)) / tau_scale),
    }


def judge(metrics: dict, err_deg: np.ndarray, t: np.ndarray, max_error_deg: float) -> None:
    """Add to a feedback replay's metrics its bound (max_error_deg [deg]), whether every
    frame's angle error err_deg (T, 4) stayed within it (`passed`; a frame with no state,
    after a divergence, did not) and, if not, the first frame and joint past it."""
    absolute = np.where(np.isfinite(err_deg), np.abs(err_deg), np.inf)
    past = np.argwhere(absolute > max_error_deg)
    metrics["max_error_deg"] = max_error_deg
    metrics["passed"] = bool(len(past) == 0)
    if len(past):
        k, i = (int(x) for x in past[0])
        metrics["first_past_bound"] = {"frame": k, "t_s": float(t[k]), "joint": JOINTS[i],
                                       "error_deg": float(err_deg[k, i]) if np.isfinite(err_deg[k, i]) else None}
