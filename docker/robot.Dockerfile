# Robot image for the Jetson Nano (arm64, Python 3.11, no CUDA): gait, servo bridge, robot camera.
# What it installs is the robot side of the service manifests (tests/test_compose.py checks it).
FROM --platform=linux/arm64 python:3.11-slim-bookworm
ENV PYTHONUNBUFFERED=1 PIP_DISABLE_PIP_VERSION_CHECK=1 UV_LINK_MODE=copy
RUN apt-get update && apt-get install -y --no-install-recommends libgl1 libglib2.0-0 \
    && rm -rf /var/lib/apt/lists/*
RUN pip install --no-cache-dir 'uv>=0.4,<1'
WORKDIR /src
COPY schemas schemas
COPY runtime runtime
COPY robot robot
COPY services/gait services/gait
COPY services/servo_bridge services/servo_bridge
COPY libs/camera_drivers libs/camera_drivers
COPY services/robot_camera services/robot_camera
RUN uv pip install --system --no-cache ./schemas ./runtime ./robot ./libs/camera_drivers \
    ./services/gait './services/servo_bridge[pca9685,imu]' \
    './services/robot_camera[webcam]'
WORKDIR /app
# No tools here (no `hyperpalm` command, mcap or cryptography): compose names each command;
# by itself the image lists the services it holds.
CMD ["python", "-m", "hyperpalm_runtime.manifest"]
