# A BNO055 IMU on the Jetson's I2C bus for the gait's balance feedback (any servo build).
#   docker compose -f docker-compose.robot.yml -f docker/compose/feetech.yml \
#                  -f docker/compose/bno055.yml up -d
services:
  servo_bridge:
    devices:
      - /dev/i2c-${HYPERPALM_SERVO_BRIDGE_IMU_I2C_BUS:-1}:/dev/i2c-${HYPERPALM_SERVO_BRIDGE_IMU_I2C_BUS:-1}
    environment:
      HYPERPALM_SERVO_BRIDGE_IMU: bno055
      HYPERPALM_SERVO_BRIDGE_IMU_I2C_BUS: ${HYPERPALM_SERVO_BRIDGE_IMU_I2C_BUS:-1}
      HYPERPALM_SERVO_BRIDGE_IMU_PLACEMENT: ${HYPERPALM_SERVO_BRIDGE_IMU_PLACEMENT:-P1}
