# Operator PC: `docker compose up` (router, camera, gesture, pose, modes, console).
# Robot (Jetson Nano): `docker compose --profile robot up gait servo_bridge robot_camera`.
# Every service joins the router; set HYPERPALM_ZENOH_CONNECT on the robot to reach the PC.
x-common: &common
  ipc: host            # Zenoh shared memory between local processes
  network_mode: host   # loopback peers and the robot link without NAT
  cap_add: [SYS_NICE]  # SCHED_FIFO for the loops on the camera-to-joints path
  ulimits:
    rtprio: 99
  restart: unless-stopped
  environment: &env
    HYPERPALM_ROBOT: ${HYPERPALM_ROBOT:-hp1}
    HYPERPALM_ZENOH_CONNECT: ${HYPERPALM_ZENOH_CONNECT:-["tcp/127.0.0.1:7447"]}
    HYPERPALM_LOG_LEVEL: ${HYPERPALM_LOG_LEVEL:-INFO}

x-operator: &operator
  <<: *common
  image: hyperpalm/operator:0.1.0
  build:
    context: .
    dockerfile: docker/operator.Dockerfile

x-robot: &robot
  <<: *common
  image: hyperpalm/robot:0.1.0
  platform: linux/arm64
  profiles: ["robot"]
  build:
    context: .
    dockerfile: docker/robot.Dockerfile

services:
  router:
    image: eclipse/zenoh:1.10.2
    network_mode: host
    restart: unless-stopped
    command: ["--listen", "tcp/0.0.0.0:7447", "--no-multicast-scouting"]

  camera:
    <<: *operator
    command: ["python", "-m", "hyperpalm_camera"]
    depends_on: [router]
    privileged: true     # the RealSense re-enumerates on reconnect
    devices:
      - /dev/bus/usb:/dev/bus/usb
    environment:
      <<: *env
      # The operator PC has a D435. Not auto: with no camera, auto runs the scripted demo hand.
      HYPERPALM_CAMERA_DRIVER: ${HYPERPALM_CAMERA_DRIVER:-realsense}

  gesture:
    <<: *operator
    command: ["python", "-m", "hyperpalm_gesture"]
    depends_on: [router]

  pose:
    <<: *operator
    command: ["python", "-m", "hyperpalm_pose"]
    depends_on: [router]

  modes:
    <<: *operator
    command: ["python", "-m", "hyperpalm_modes"]
    depends_on: [router]

  console:
    <<: *operator
    command: ["python", "-m", "hyperpalm_console"]
    depends_on: [router]
    environment:
      <<: *env
      HYPERPALM_CONSOLE_HOST: ${HYPERPALM_CONSOLE_HOST:-127.0.0.1}  # it acts with the operator identity
      HYPERPALM_CONSOLE_PORT: ${HYPERPALM_CONSOLE_PORT:-8080}

  gait:
    <<: *robot
    command: ["python", "-m", "hyperpalm_gait"]

  servo_bridge:
    <<: *robot
    command: ["python", "-m", "hyperpalm_servo_bridge"]
    devices:
      - /dev/ttyUSB0:/dev/ttyUSB0   # Feetech / Dynamixel bus adapter
      - /dev/i2c-1:/dev/i2c-1       # PCA9685 on the Jetson's I2C bus 1
    environment:
      <<: *env
      HYPERPALM_SERVO_BRIDGE_DRIVER: ${HYPERPALM_SERVO_BRIDGE_DRIVER:-pca9685}

  robot_camera:
    <<: *robot
    command: ["python", "-m", "hyperpalm_robot_camera"]
    devices:
      - /dev/video0:/dev/video0
    environment:
      <<: *env
      HYPERPALM_ROBOT_CAMERA_DRIVER: ${HYPERPALM_ROBOT_CAMERA_DRIVER:-webcam}
