"""HyperPalm pose service: the hand's 6D pose from landmarks and depth."""

from hyperpalm_pose.estimator import PoseEstimator, PoseResult
from hyperpalm_pose.geometry import Intrinsics
from hyperpalm_pose.registry import METHODS, create_estimator

__all__ = ["METHODS", "Intrinsics", "PoseEstimator", "PoseResult", "create_estimator"]
