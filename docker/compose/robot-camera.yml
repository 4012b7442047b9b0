# The robot's front camera (a USB webcam, V4L2) streams JPEG frames to the console.
#   docker compose -f docker-compose.robot.yml -f docker/compose/<servos>.yml \
#                  -f docker/compose/robot-camera.yml up -d
services:
  robot_camera:
    image: hyperpalm/robot:0.1.0
    platform: linux/arm64
    build:
      context: .
      dockerfile: docker/robot.Dockerfile
    command: ["python", "-m", "hyperpalm_robot_camera"]
    depends_on: [router]
    ipc: host
    network_mode: host
    restart: unless-stopped
    devices:
      - ${HYPERPALM_ROBOT_CAMERA_DEVICE:-/dev/video0}:/dev/video${HYPERPALM_ROBOT_CAMERA_WEBCAM_INDEX:-0}
    environment:
      HYPERPALM_ROBOT: ${HYPERPALM_ROBOT:-hp1}
      HYPERPALM_ZENOH_CONNECT: '["tcp/127.0.0.1:7447"]'
      HYPERPALM_LOG_LEVEL: ${HYPERPALM_LOG_LEVEL:-INFO}
      HYPERPALM_ROBOT_CAMERA_DRIVER: webcam
      HYPERPALM_ROBOT_CAMERA_WEBCAM_INDEX: ${HYPERPALM_ROBOT_CAMERA_WEBCAM_INDEX:-0}
