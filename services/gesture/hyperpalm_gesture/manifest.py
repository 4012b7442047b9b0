"""MediaPipe landmarks and the gesture MLP, on the operator PC."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="gesture",
    side="operator",
    module="hyperpalm_gesture",
    service="hyperpalm_gesture.service:GestureService",
    settings="hyperpalm_gesture.settings:GestureSettings",
    subscribes=(keys.COLOR,),
    # hand/enrol comes from this package's `hyperpalm enrol` (enrol.py), not the service loop
    publishes=(keys.LANDMARKS, keys.GESTURE, keys.ENROL),
)
