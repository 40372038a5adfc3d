# roomflow: `make demo` and `make test` install what is missing (idempotent), then run.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
APT_PACKAGES := libusb-1.0-0 ffmpeg openfoam openmpi-bin chromium
export WM_PROJECT_DIR ?= /usr/share/openfoam
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export PIP_DISABLE_PIP_VERSION_CHECK := 1
PYTEST_ARGS ?=
DEMO_OUT ?= demo-out
FLEET_DEMO_OUT ?= fleet-demo-out

.PHONY: setup system venv source-paths web demo fleet-demo images test test-fast bench proto lint clean

setup: system venv web

# System packages through apt-get, only when one is missing.
system:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing system packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi

# The project venv; reinstalled only when pyproject.toml changes. The editable install is plain
# path entries (roomflow-source.pth: shared/ and every services/<stage>/), not setuptools' import
# hook, so IDEs and import-graph tools resolve every module from the source tree.
venv: $(VENV)/.installed
$(VENV)/.installed: pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	@$(PIP) install -q --upgrade pip 2>&1 | grep -v -i warning || true
	@$(PIP) install -q -e '.[dev]' 2>&1 | grep -v -i -E "warning|location" || true
	@$(MAKE) --no-print-directory source-paths
	@$(PY) -c "import roomflow.core, open3d, pycolmap, cv2, nats, minio"
	@touch $@

# Replace setuptools' editable finder by one .pth line per source root.
source-paths:
	@site=$$($(PY) -c "import sysconfig; print(sysconfig.get_paths()['purelib'])"); \
	rm -f $$site/__editable__*roomflow*; rm -rf $(CURDIR)/roomflow.egg-info; \
	{ echo "$(CURDIR)/shared"; for d in $(CURDIR)/services/*/; do echo "$${d%/}"; done; } > $$site/roomflow-source.pth

# The editor page (services/editor/web: three.js + esbuild from npm) bundled into the package's
# static/ folder; rebuilt only when its sources or lock file change. Node comes from apt when missing.
EDITOR_WEB := services/editor/web
EDITOR_STATIC := services/editor/roomflow/editor/static
web: $(EDITOR_STATIC)/editor.js
$(EDITOR_WEB)/node_modules/.installed: $(EDITOR_WEB)/package-lock.json
	@command -v npm >/dev/null || { SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq --no-install-recommends nodejs npm >/dev/null; }
	@cd $(EDITOR_WEB) && npm ci --no-audit --no-fund --loglevel=error
	@touch $@
$(EDITOR_STATIC)/editor.js: $(EDITOR_WEB)/node_modules/.installed $(EDITOR_WEB)/build.mjs $(EDITOR_WEB)/index.html $(EDITOR_WEB)/editor.css $(wildcard $(EDITOR_WEB)/src/*.js)
	@cd $(EDITOR_WEB) && node build.mjs

demo: setup
	$(VENV)/bin/roomflow demo --out $(DEMO_OUT)

# Four tiny rooms through nats-server + S3 + one worker per stage + the orchestrator (all on
# 127.0.0.1), one worker SIGKILLed mid-run and restarted; prints the campus table.
fleet-demo: setup
	$(PY) -m roomflow.fleet.demo --out $(FLEET_DEMO_OUT)

# Registry-free images (debootstrap minbase bookworm base + docker import; pip through the host's CA):
# runtime, orchestrator, stub, nats, s3 (docker/docker-compose.yml --profile stubbed). Needs dockerd
# running as root; layers are cached.
images:
	docker/build-light-images.sh

test: setup
	$(VENV)/bin/lint-imports --no-cache
	$(VENV)/bin/pytest -q $(PYTEST_ARGS)

test-fast: setup
	$(VENV)/bin/pytest -q -m "not slow and not integration" $(PYTEST_ARGS)

bench: setup
	$(PY) -m roomflow.core.bench

proto: venv
	$(VENV)/bin/roomflow schemas --out proto

lint: venv
	$(VENV)/bin/lint-imports --no-cache

clean:
	rm -rf $(DEMO_OUT) .pytest_cache
