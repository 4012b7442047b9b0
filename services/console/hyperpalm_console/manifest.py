"""The operator's web page, on the operator PC."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="console",
    side="operator",
    module="hyperpalm_console",
    service="hyperpalm_console.service:ConsoleService",
    settings="hyperpalm_console.settings:ConsoleSettings",
    subscribes=(
        keys.COLOR,
        keys.LANDMARKS,
        keys.GESTURE,
        keys.ENROL,
        keys.HAND_POSE,
        keys.MODE_STATE,
        keys.PREVIEW,
        keys.BODY_COMMAND,
        keys.JOINT_TARGETS,
        keys.JOINT_STATES,
        keys.BODY_STATE,
        keys.ROBOT_CAMERA,
        keys.SAFETY_STATE,
        keys.HEALTH,
    ),
    publishes=(keys.ESTOP, keys.ESTOP_RESET, keys.PREVIEW_CONFIRM),
    fake={"port": 0},
)
