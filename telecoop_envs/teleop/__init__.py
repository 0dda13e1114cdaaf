"""The operator's side: the channel, via-point actions, the haptic master and its coupling
to the replica, the operator link that joins them, and what an operator may know."""

from telecoop_envs.teleop.channel import ChannelConfig, DelayChannel
from telecoop_envs.teleop.haptic_coupling import HapticConfig, HapticMapping, HapticTeleoperation
from telecoop_envs.teleop.haptic_master import HapticDevice, HapticDeviceParams, HumanHandParams, MasterControlParams
from telecoop_envs.teleop.operator_link import ACTION_MODES, OperatorLink
from telecoop_envs.teleop.operator_view import HapticView, Operator, OperatorView
from telecoop_envs.teleop.via_point_actions import ViaPointActionConfig, ViaPointActionMap, WorkspaceBounds

__all__ = [
    "ACTION_MODES",
    "ChannelConfig",
    "DelayChannel",
    "HapticConfig",
    "HapticDevice",
    "HapticDeviceParams",
    "HapticMapping",
    "HapticTeleoperation",
    "HapticView",
    "HumanHandParams",
    "MasterControlParams",
    "Operator",
    "OperatorLink",
    "OperatorView",
    "ViaPointActionConfig",
    "ViaPointActionMap",
    "WorkspaceBounds",
]
