"""``cp_mpc``: the capture-point MPC of the paper (ankle + hip strategies), registered as ``cp_mpc``.

Modules: ``model`` (LIPM + flywheel per axis, exact discretisation, condensing), ``qp`` (the per-axis QP:
typed data, scaling, the ProxQP workspace), ``controller`` (:class:`CpMpcController`).
"""

from surena_controllers.cp_mpc.controller import CpMpcController, CpMpcParams

__all__ = ["CpMpcController", "CpMpcParams"]
