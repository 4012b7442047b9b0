"""The robot's front camera, on the robot (in the demo the simulator renders that view)."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="robot_camera",
    side="robot",
    module="hyperpalm_robot_camera",
    service="hyperpalm_robot_camera.service:RobotCameraService",
    settings="hyperpalm_robot_camera.settings:RobotCameraSettings",
    subscribes=(),
    publishes=(keys.ROBOT_CAMERA,),
    extras=("webcam",),
    in_demo=False,
)
