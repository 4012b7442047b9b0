"""The gesture state machine and the hand-to-body mapping, on the operator PC."""

from hyperpalm_runtime.manifest import ServiceManifest
from hyperpalm_schemas import keys

MANIFEST = ServiceManifest(
    name="modes",
    side="operator",
    module="hyperpalm_modes",
    service="hyperpalm_modes.service:ModesService",
    settings="hyperpalm_modes.settings:ModesSettings",
    subscribes=(
        keys.CAMERA_INFO,
        keys.GESTURE,
        keys.HAND_POSE,
        keys.SAFETY_STATE,
        keys.PREVIEW_CONFIRM,
        keys.PARAMS_CHANGED,
    ),
    publishes=(keys.MODE_STATE, keys.BODY_COMMAND, keys.PREVIEW),
    serves=(keys.MODES_QUERY,),
    asks=(keys.CLOCK_QUERY,),
)
