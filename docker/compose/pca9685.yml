# Hobby PWM servos on a PCA9685 board on the Jetson's I2C bus (pins 3/5: bus 1).
#   docker compose -f docker-compose.robot.yml -f docker/compose/pca9685.yml up -d
services:
  servo_bridge:
    devices:
      - /dev/i2c-${HYPERPALM_SERVO_BRIDGE_I2C_BUS:-1}:/dev/i2c-${HYPERPALM_SERVO_BRIDGE_I2C_BUS:-1}
    volumes:
      - type: bind   # long form: a missing file is an error, never an empty directory
        source: ${HYPERPALM_CALIBRATION:-./calibration/pca9685.toml}
        target: /etc/hyperpalm/calibration.toml
        read_only: true
    environment:
      HYPERPALM_SERVO_BRIDGE_DRIVER: pca9685
      HYPERPALM_SERVO_BRIDGE_CALIBRATION_FILE: /etc/hyperpalm/calibration.toml
      HYPERPALM_SERVO_BRIDGE_I2C_BUS: ${HYPERPALM_SERVO_BRIDGE_I2C_BUS:-1}
      HYPERPALM_SERVO_BRIDGE_I2C_ADDRESS: ${HYPERPALM_SERVO_BRIDGE_I2C_ADDRESS:-64}
      HYPERPALM_SERVO_BRIDGE_PWM_HZ: ${HYPERPALM_SERVO_BRIDGE_PWM_HZ:-50}
