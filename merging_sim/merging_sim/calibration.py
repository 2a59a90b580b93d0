"""The simulated cell's own "true" geometry, ROS-free: the planner's cell (the YAML) with calibration errors, as a
real cell differs from its drawing. Each ball joint (part frame) and each positioner's axis base (world frame) is
off by an error drawn uniformly within +/- error (m) per coordinate; the axis zeros stay where the nominal cell
puts them, plus the base errors. A merge planned on the nominal cell then ends off target by about that much."""

from __future__ import annotations

import dataclasses

import numpy as np

from merging_core.system_model import SystemModel


def calibrated_cell(model: SystemModel, error: float, seed: int) -> SystemModel:
    """model as the simulated cell really is: joints and bases off by up to error m (per coordinate, from seed)."""
    if error == 0.0:
        return model
    rng = np.random.default_rng(seed)
    joint_errors, base_errors = rng.uniform(-error, error, (2, 4, 3))
    positioners = tuple(
        dataclasses.replace(p, ball_joint=p.ball_joint + e)
        for p, e in zip(model.positioners, joint_errors, strict=True)
    )
    true = dataclasses.replace(model, positioners=positioners)
    nominal_zero = true.nominal_rotation.apply(true.ball_joints) + true.nominal_position
    return dataclasses.replace(true, base_offsets=model.axis_bases + base_errors - nominal_zero)
