"""Body-pose IK and the trot gait, on the robot."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="gait",
    side="robot",
    module="hyperpalm_gait",
    service="hyperpalm_gait.service:GaitService",
    settings="hyperpalm_gait.settings:GaitSettings",
    subscribes=(keys.BODY_COMMAND, keys.JOINT_STATES, keys.BODY_STATE, keys.SAFETY_STATE),
    publishes=(keys.JOINT_TARGETS,),
)
