# An operator PC with a USB webcam instead of the D435 (no depth: pose runs its no-depth mode).
#   docker compose -f docker-compose.yml -f docker/compose/operator-webcam.yml up -d
services:
  camera:
    devices:
      - ${HYPERPALM_CAMERA_DEVICE:-/dev/video0}:/dev/video${HYPERPALM_CAMERA_WEBCAM_INDEX:-0}
    environment:
      HYPERPALM_CAMERA_DRIVER: webcam
      HYPERPALM_CAMERA_WEBCAM_INDEX: ${HYPERPALM_CAMERA_WEBCAM_INDEX:-0}
