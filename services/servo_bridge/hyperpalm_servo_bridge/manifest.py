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
    # smbus2 for the I2C parts; the serial buses need only pyserial (the vendor SDKs are test
    # oracles for the packet layers: the root's dev group)
    extras=("pca9685", "imu"),
    fake={"driver": "dry-run"},
)
