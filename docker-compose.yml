# Operator PC: `docker compose up` starts this machine's router and camera, gesture, pose, modes
# and console. The robot (Jetson) runs docker-compose.robot.yml with one override per build; the
# README's "Deployment" section goes through it step by step.
#
# One router per machine. Every service here joins the PC's router on loopback; that router
# links to the robot's router over mutual TLS with the configs `hyperpalm certs` writes
# (./certs, or HYPERPALM_CERTS), so nothing but the TLS link leaves either machine.
x-common: &common
  ipc: host            # Zenoh shared memory between local processes
  network_mode: host   # loopback peers and the robot link without NAT
  cap_add: [SYS_NICE]  # SCHED_FIFO for every service on the camera-to-joints path, gesture too
  ulimits:
    rtprio: 99
  restart: unless-stopped
  environment: &env
    HYPERPALM_ROBOT: ${HYPERPALM_ROBOT:-hp1}
    HYPERPALM_ZENOH_CONNECT: '["tcp/127.0.0.1:7447"]'   # this machine's router
    HYPERPALM_LOG_LEVEL: ${HYPERPALM_LOG_LEVEL:-INFO}

x-operator: &operator
  <<: *common
  image: hyperpalm/operator:0.1.0
  build:
    context: .
    dockerfile: docker/operator.Dockerfile
  depends_on: [router]

services:
  router:
    # The PC's router: loopback TCP for the services above, mutual TLS to the robot's router
    # (operator.json5 from `hyperpalm certs ./certs --robot-host <jetson> --mount /certs`).
    image: hyperpalm/operator:0.1.0
    build:
      context: .
      dockerfile: docker/operator.Dockerfile
    network_mode: host
    restart: unless-stopped
    volumes:
      - ${HYPERPALM_CERTS:-./certs}:/certs:ro
    cap_add: [SYS_NICE]  # --realtime: SCHED_FIFO, as the loops whose messages it carries
    ulimits:
      rtprio: 99
    # The runtime's router (the zenoh of the services, and the one the fault table and the
    # security tests ran), in this machine's image.
    command: ["python", "-m", "hyperpalm_runtime.router", "--config", "/certs/operator.json5", "--realtime", "15"]

  camera:
    <<: *operator
    command: ["python", "-m", "hyperpalm_camera"]
    privileged: true     # the RealSense re-enumerates on reconnect
    devices:
      - /dev/bus/usb:/dev/bus/usb   # present on every Linux host with USB
    environment:
      <<: *env
      # The operator PC has a D435 (docker/compose/operator-webcam.yml for a USB webcam). Not
      # auto: with no camera, auto runs the scripted demo hand.
      HYPERPALM_CAMERA_DRIVER: ${HYPERPALM_CAMERA_DRIVER:-realsense}

  gesture:
    <<: *operator
    command: ["python", "-m", "hyperpalm_gesture"]

  pose:
    <<: *operator
    command: ["python", "-m", "hyperpalm_pose"]

  modes:
    <<: *operator
    command: ["python", "-m", "hyperpalm_modes"]
    environment:
      <<: *env
      # The measured-offset interlock: no driving while the PC's and the robot's clocks are
      # further apart than this (keep both on chrony; the README's clock step).
      HYPERPALM_MODES_MAX_CLOCK_OFFSET_MS: ${HYPERPALM_MODES_MAX_CLOCK_OFFSET_MS:-100}

  console:
    <<: *operator
    command: ["python", "-m", "hyperpalm_console"]
    environment:
      <<: *env
      HYPERPALM_CONSOLE_HOST: ${HYPERPALM_CONSOLE_HOST:-127.0.0.1}  # it acts with the operator identity
      HYPERPALM_CONSOLE_PORT: ${HYPERPALM_CONSOLE_PORT:-8080}
