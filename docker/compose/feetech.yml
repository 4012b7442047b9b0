# Feetech STS/SCS serial bus servos on a USB bus adapter (e.g. the Waveshare/FE-URT-1 board).
#   docker compose -f docker-compose.robot.yml -f docker/compose/feetech.yml up -d
services:
  servo_bridge:
    devices:
      - ${HYPERPALM_SERVO_BRIDGE_PORT:-/dev/ttyUSB0}:${HYPERPALM_SERVO_BRIDGE_PORT:-/dev/ttyUSB0}
    volumes:
      - type: bind   # long form: a missing file is an error, never an empty directory
        source: ${HYPERPALM_CALIBRATION:-./calibration/feetech.toml}
        target: /etc/hyperpalm/calibration.toml
        read_only: true
    environment:
      HYPERPALM_SERVO_BRIDGE_DRIVER: feetech
      HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE: /etc/hyperpalm/calibration.toml
      HYPERPALM_SERVO_BRIDGE_PORT: ${HYPERPALM_SERVO_BRIDGE_PORT:-/dev/ttyUSB0}
      HYPERPALM_SERVO_BRIDGE_BAUDRATE: ${HYPERPALM_SERVO_BRIDGE_BAUDRATE:-1000000}
      HYPERPALM_SERVO_BRIDGE_FEETECH_SERIES: ${HYPERPALM_SERVO_BRIDGE_FEETECH_SERIES:-sts}
