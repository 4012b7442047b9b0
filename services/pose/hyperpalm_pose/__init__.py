"""HyperPalm pose service: the hand's 6D pose from landmarks and depth."""

from hyperpalm_pose.estimator import PoseEstimator, PoseResult
from hyperpalm_pose.registry import METHODS, create_estimator
from hyperpalm_schemas.camera_model import Intrinsics

__all__ = ["METHODS", "Intrinsics", "PoseEstimator", "PoseResult", "create_estimator"]
