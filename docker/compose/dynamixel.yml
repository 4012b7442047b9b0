# Dynamixel (protocol 2.0) servos on a U2D2 or similar USB adapter.
#   docker compose -f docker-compose.robot.yml -f docker/compose/dynamixel.yml up -d
services:
  servo_bridge:
    devices:
      - ${HYPERPALM_SERVO_BRIDGE_PORT:-/dev/ttyUSB0}:${HYPERPALM_SERVO_BRIDGE_PORT:-/dev/ttyUSB0}
    volumes:
      - type: bind   # long form: a missing file is an error, never an empty directory
        source: ${HYPERPALM_CALIBRATION:-./calibration/dynamixel.toml}
        target: /etc/hyperpalm/calibration.toml
        read_only: true
    environment:
      HYPERPALM_SERVO_BRIDGE_DRIVER: dynamixel
      HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE: /etc/hyperpalm/calibration.toml
      HYPERPALM_SERVO_BRIDGE_PORT: ${HYPERPALM_SERVO_BRIDGE_PORT:-/dev/ttyUSB0}
      HYPERPALM_SERVO_BRIDGE_BAUDRATE: ${HYPERPALM_SERVO_BRIDGE_BAUDRATE:-1000000}
