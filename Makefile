# HyperPalm's single entry point: the README, pre-commit and CI all call these targets.
SHELL := /bin/bash
PYTHON ?= python3
UV := $(PYTHON) -m uv
VENV := .venv
RUN := $(UV) run --frozen --no-sync
export SSL_CERT_FILE ?= /etc/ssl/certs/ca-certificates.crt
export MUJOCO_GL ?= egl
export UV_LINK_MODE ?= copy
# where a CPU build of torch lies (training only); any pip index with torch works too
TORCH_WHEELS ?= /opt/wheels

.PHONY: uv install install-runtime demo test test-deps test-unit test-integration test-slim lint fmt \
        typecheck bench profile train-gesture train-gesture-check loso-gesture gesture-torch hand-model schemas clean

## install: every package of the workspace in .venv with every extra and the dev tools (ruff,
## mypy, pytest, Playwright: the root's `dev` group), plus the hand-landmark model bundle
# An environment made before the lock dropped mediapipe's opencv-contrib-python lost `cv2/` when
# uv removed that package (both unpack into it): the second line puts the headless build back.
SYNC_ALL := $(UV) sync --frozen --all-packages --all-extras
install: uv
	$(SYNC_ALL)
	@$(RUN) python -c "import cv2" 2>/dev/null || $(SYNC_ALL) --reinstall-package opencv-python-headless
	$(MAKE) --no-print-directory hand-model

## install-runtime: only what runs (every service and the `hyperpalm` tools, the MuJoCo sim for
## the demo), no dev tools; --inexact keeps whatever a `make install` added before
RUNTIME_EXTRAS := --extra sim
SYNC_RUNTIME := $(UV) sync --frozen --all-packages --no-dev --inexact $(RUNTIME_EXTRAS)
install-runtime: uv
	$(SYNC_RUNTIME)
	@$(RUN) python -c "import cv2" 2>/dev/null || $(SYNC_RUNTIME) --reinstall-package opencv-python-headless
	$(MAKE) --no-print-directory hand-model

uv:
	@$(PYTHON) -m uv --version >/dev/null 2>&1 || $(PYTHON) -m pip install --quiet 'uv>=0.4,<1'

## hand-model: build and cache MediaPipe's HandLandmarker .task from the mediapipe 0.10.21 wheel
hand-model:
	@if $(RUN) python -c "import hyperpalm_gesture.model_bundle" 2>/dev/null; then \
	  $(RUN) python -m hyperpalm_gesture.model_bundle; fi

## demo: the runtime install, then the whole pipeline on the built-in demo source with the
## simulated robot
demo: install-runtime
	$(RUN) hyperpalm demo $(DEMO_ARGS)

## test: install what the tests need, then lint, type-check and run the whole suite
test: install test-deps
	$(MAKE) --no-print-directory lint typecheck
	$(RUN) python -m hyperpalm_schemas.export --check
	$(RUN) pytest $(PYTEST_ARGS)

## test-deps: system packages for browser and compose tests (Debian, as root; skipped otherwise)
test-deps:
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  need=""; command -v chromium >/dev/null || need="$$need chromium"; \
	  command -v docker-compose >/dev/null || need="$$need docker-compose"; \
	  if [ -n "$$need" ]; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$need) >/dev/null \
	      || echo "could not install$$need: their tests will be skipped"; fi; \
	else echo "not root or no apt-get: browser and compose-CLI tests may be skipped"; fi

test-unit:
	$(RUN) pytest -m "not integration"

test-integration:
	$(RUN) pytest -m integration

## test-slim: the robot image's install set (from the manifests) installs and starts without
## mediapipe, onnxruntime or the tools; no robot service loads OpenCV
test-slim:
	$(RUN) pytest tests/test_slim_install.py

lint:
	$(RUN) ruff check .
	$(RUN) ruff format --check .

fmt:
	$(RUN) ruff format .
	$(RUN) ruff check --fix .

# Two passes: the packages by name (each carries py.typed, so one package's use of another is
# checked against its real types), then the tests, benches and scripts beside them as files.
PACKAGES := $(notdir $(wildcard schemas/hyperpalm_* runtime/hyperpalm_* robot/hyperpalm_* \
              libs/*/hyperpalm_* services/*/hyperpalm_* tools/hyperpalm_*))
BESIDE := $(wildcard bench tests */tests libs/*/tests services/*/tests services/*/bench services/*/tools)
typecheck:
	$(RUN) mypy $(addprefix -p ,$(PACKAGES))
	$(RUN) mypy $(BESIDE)

## schemas: re-export the JSON schema snapshot after a deliberate message change
schemas:
	$(RUN) python -m hyperpalm_schemas.export

## bench: the pipeline benchmark (see README)
bench:
	$(RUN) hyperpalm bench

## profile: cProfile of one service's tick in process, e.g. make profile SERVICE=gait
## (docs/profiling.md; SERVICE: gait, servo_bridge, servo_bridge_dry, camera, pose)
SERVICE ?= gait
profile:
	nice -n 10 $(RUN) python bench/tick_cost.py --profile $(SERVICE) --sort tottime

## train-gesture: fetch and verify the gesture data (from $$HYPERPALM_DATA), retrain both gesture
## models and rewrite the report (torch, CPU build, training only). A quick run that leaves the
## shipped models alone: make train-gesture GESTURE_TRAIN_ARGS="--epochs 2 --out build/gesture-quick"
# torch goes to build/torch, outside the venv, so that `uv sync` never removes it.
GESTURE_DATA := build/gesture-data
GESTURE_TRAIN_ARGS ?=
train-gesture: gesture-torch
	$(RUN) hyperpalm data fetch --dest $(GESTURE_DATA)
	HYPERPALM_DATA=$(GESTURE_DATA) PYTHONPATH=build/torch $(RUN) python -m hyperpalm_gesture.training.train --temperature-from-loso $(GESTURE_TRAIN_ARGS)
	@if [ -z "$(findstring --out,$(GESTURE_TRAIN_ARGS))" ]; then \
	  HYPERPALM_DATA=$(GESTURE_DATA) $(RUN) python -m hyperpalm_gesture.training.report; fi

## train-gesture-check: the training entry point on the sample in the repository (a few epochs,
## no data folder) writes an ONNX model the service loads (about 15 s of CPU)
train-gesture-check: gesture-torch
	PYTHONPATH=build/torch $(RUN) pytest -p no:cacheprovider services/gesture/tests/test_train_entry.py -q

## loso-gesture: leave-one-source-out for the paper model and the default (slow: ~10 min each)
loso-gesture: gesture-torch
	$(RUN) hyperpalm data fetch --dest $(GESTURE_DATA)
	for c in paper default; do \
	  HYPERPALM_DATA=$(GESTURE_DATA) PYTHONPATH=build/torch nice -n 10 $(RUN) python -m hyperpalm_gesture.training.loso --config $$c || exit 1; done
	HYPERPALM_DATA=$(GESTURE_DATA) $(RUN) python -m hyperpalm_gesture.training.report

gesture-torch:
	$(UV) pip install --quiet --target build/torch --find-links $(TORCH_WHEELS) 'torch==2.13.0'

clean:
	rm -rf $(VENV) .mypy_cache .ruff_cache .pytest_cache
