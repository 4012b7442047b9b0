"""The 6D hand pose from landmarks and depth, on the operator PC."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="pose",
    side="operator",
    module="hyperpalm_pose",
    service="hyperpalm_pose.service:PoseService",
    settings="hyperpalm_pose.settings:PoseSettings",
    subscribes=(keys.CAMERA_INFO, keys.DEPTH, keys.LANDMARKS),
    publishes=(keys.HAND_POSE,),
)
