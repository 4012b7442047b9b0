"""The hand camera: colour, depth and intrinsics on the operator PC."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="camera",
    side="operator",
    module="hyperpalm_camera",
    service="hyperpalm_camera.service:CameraService",
    settings="hyperpalm_camera.settings:CameraSettings",
    subscribes=(keys.LANDMARKS,),  # frame_seq only: skip captures while the landmarker is busy
    publishes=(keys.COLOR, keys.DEPTH, keys.CAMERA_INFO),
    extras=("realsense",),
    fake={"driver": "demo"},
)
