# Robot (Jetson Nano, arm64): this machine's router, the gait and the servo bridge. Always with
# one override for the servo build, and the camera one if the robot has a front camera:
#
#   docker compose -f docker-compose.robot.yml -f docker/compose/feetech.yml up -d
#   docker compose -f docker-compose.robot.yml -f docker/compose/pca9685.yml \
#                  -f docker/compose/robot-camera.yml up -d
#
# Devices are mapped only by the override that needs them (Docker refuses to start a container
# whose device is absent). Without an override the servo bridge runs the dry-run driver: it
# moves nothing and says so.
x-robot: &robot
  ipc: host
  network_mode: host
  cap_add: [SYS_NICE]
  ulimits:
    rtprio: 99
  restart: unless-stopped
  image: hyperpalm/robot:0.1.0
  platform: linux/arm64
  build:
    context: .
    dockerfile: docker/robot.Dockerfile
  depends_on: [router]
  environment: &env
    HYPERPALM_ROBOT: ${HYPERPALM_ROBOT:-hp1}
    HYPERPALM_ZENOH_CONNECT: '["tcp/127.0.0.1:7447"]'   # this machine's router
    HYPERPALM_LOG_LEVEL: ${HYPERPALM_LOG_LEVEL:-INFO}

services:
  router:
    # The robot's router: loopback TCP for the services here, the mutual-TLS listener for the
    # PC's router, and the access control that lets only the operator send control keys
    # (robot.json5 from `hyperpalm certs ... --mount /certs`, with ca.pem, robot.pem, robot.key).
    image: hyperpalm/robot:0.1.0
    platform: linux/arm64
    build:
      context: .
      dockerfile: docker/robot.Dockerfile
    network_mode: host
    restart: unless-stopped
    volumes:
      - ${HYPERPALM_CERTS:-./certs}:/certs:ro
    cap_add: [SYS_NICE]  # --realtime: SCHED_FIFO, as the loops whose messages it carries
    ulimits:
      rtprio: 99
    # The runtime's router (the zenoh of the services, and the one the fault table and the
    # security tests ran), in this machine's image.
    command: ["python", "-m", "hyperpalm_runtime.router", "--config", "/certs/robot.json5", "--realtime", "15"]

  gait:
    <<: *robot
    command: ["python", "-m", "hyperpalm_gait"]

  servo_bridge:
    <<: *robot
    command: ["python", "-m", "hyperpalm_servo_bridge"]
