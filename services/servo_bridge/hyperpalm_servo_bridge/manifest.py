"""The safety chain and the servo drivers, on the robot."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="servo_bridge",
    side="robot",
    module="hyperpalm_servo_bridge",
    service="hyperpalm_servo_bridge.service:ServoBridgeService",
    settings="hyperpalm_servo_bridge.settings:ServoBridgeSettings",
    subscribes=(keys.JOINT_TARGETS, keys.ESTOP, keys.ESTOP_RESET),
    publishes=(keys.JOINT_STATES, keys.BODY_STATE, keys.SAFETY_STATE, keys.ROBOT_CAMERA),
    serves=(keys.CLOCK_QUERY,),
    extras=("pca9685", "dynamixel", "imu"),
    fake={"driver": "dry-run"},
)
