# Operator PC image: camera, gesture, pose, modes and console (x86_64 or arm64, CPU only), and the
# `hyperpalm` tools. What it installs is the operator side of the service manifests.
FROM python:3.11-slim-bookworm
ENV PYTHONUNBUFFERED=1 PIP_DISABLE_PIP_VERSION_CHECK=1 UV_LINK_MODE=copy
# libusb-1.0-0: pyrealsense2 loads it at import (without it `realsense` fails and `auto` falls
# back to the demo); usbutils for `lsusb` when a camera is not found.
RUN apt-get update && apt-get install -y --no-install-recommends libgl1 libglib2.0-0 libegl1 \
    libusb-1.0-0 usbutils \
    && rm -rf /var/lib/apt/lists/*
# The D400 udev rules, for the host (udev does not run in a container): the README's deployment
# section copies them out of the repository or this image.
COPY docker/udev/99-realsense-libusb.rules /etc/udev/rules.d/
RUN pip install --no-cache-dir 'uv>=0.4,<1'
WORKDIR /src
COPY schemas schemas
COPY runtime runtime
COPY robot robot
COPY tools tools
COPY libs/camera_drivers libs/camera_drivers
COPY libs/hand_model libs/hand_model
COPY services/camera services/camera
COPY services/gesture services/gesture
COPY services/pose services/pose
COPY services/modes services/modes
COPY services/console services/console
# One OpenCV: mediapipe's opencv-contrib-python is dropped for opencv-python-headless, as in the
# workspace lock ([tool.uv] override-dependencies).
COPY docker/opencv-override.txt docker/opencv-override.txt
RUN uv pip install --system --no-cache --override docker/opencv-override.txt ./schemas ./runtime ./robot ./libs/camera_drivers ./libs/hand_model ./tools \
    './services/camera[realsense]' \
    ./services/gesture ./services/pose ./services/modes ./services/console
# The hand model is built from the mediapipe 0.10.21 wheel at image build time, never at run time.
RUN python -m hyperpalm_gesture.model_bundle
WORKDIR /app
CMD ["hyperpalm", "keys"]
