"""State estimation from the robot's own sensors, sensor models, and the controllers' (possibly wrong) model.

- :mod:`~surena_sim.estimation.sensors`: what the sensors read (pelvis IMU gyro / accelerometer, joint
  encoders, ankle force/torque), with noise, bias and quantisation (``[sensors]``), seeded.
- :mod:`~surena_sim.estimation.kinematic_inertial`: the default estimator (``[estimator] name =
  "kinematic_inertial"``): base attitude from the IMU, base position and velocity from the loaded stance
  foot's kinematics fused with the accelerometer in a Kalman filter; it never reads the free joint.
- :mod:`~surena_sim.estimation.mismatch`: the controllers' Pinocchio model with ``[mismatch]`` applied.

``ground_truth`` (an oracle, labelled so in summary.json) reads the simulator's free joint; it is what
:class:`surena_sim.estimate.StateEstimator` does on the simulator's own ``MjData``.
"""

from surena_sim.scenario import ESTIMATORS

__all__ = ["ESTIMATORS"]
