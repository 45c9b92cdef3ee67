"""The base-state estimator's errors against the plant, from a run's log (docs/metrics.md)."""

from __future__ import annotations

from typing import Any

import numpy as np


def base_estimate_errors(log: dict[str, Any]) -> dict[str, float]:
    """Errors of the logged estimate (``base_*_est``) against the plant's values.

    * ``base_velocity_rmse_mps``: RMS over the run of ‖v̂ − v‖ (world frame, 3-D) [m/s];
    * ``base_position_drift_m``: horizontal ‖p̂ − p‖ at the end of the run [m];
    * ``base_displacement_m``: horizontal distance from the start to the end of the run [m]
      (for the experiments' straight walks, the distance walked; the trunk's sway within a
      gait cycle is not counted), and ``base_position_drift_fraction`` = drift /
      displacement (NaN for a displacement under 1 cm: standing);
    * ``yaw_drift_rad``: |ψ̂ − ψ| at the end (wrapped to ±π) [rad];
    * ``base_height_error_rms_m``: RMS of ẑ − z over the run [m].
    """
    p = np.asarray(log["base_pos_W"])
    p_hat = np.asarray(log["base_pos_est_W"])
    v = np.asarray(log["base_vel_W"])
    v_hat = np.asarray(log["base_vel_est_W"])
    yaw = np.asarray(log["base_rpy"])[:, 2]
    yaw_hat = np.asarray(log["base_rpy_est"])[:, 2]
    if len(p) == 0:
        nan = float("nan")
        keys = (
            "base_velocity_rmse_mps", "base_position_drift_m", "base_displacement_m",
            "base_position_drift_fraction", "yaw_drift_rad", "base_height_error_rms_m",
        )  # fmt: skip
        return dict.fromkeys(keys, nan)
    drift = float(np.linalg.norm(p_hat[-1, :2] - p[-1, :2]))
    path = float(np.linalg.norm(p[-1, :2] - p[0, :2]))
    return {
        "base_velocity_rmse_mps": float(np.sqrt(np.mean(np.sum((v_hat - v) ** 2, axis=1)))),
        "base_position_drift_m": drift,
        "base_displacement_m": path,
        "base_position_drift_fraction": drift / path if path >= 0.01 else float("nan"),
        "yaw_drift_rad": float(abs(np.angle(np.exp(1j * (yaw_hat[-1] - yaw[-1]))))),
        "base_height_error_rms_m": float(np.sqrt(np.mean((p_hat[:, 2] - p[:, 2]) ** 2))),
    }


__all__ = ["base_estimate_errors"]
