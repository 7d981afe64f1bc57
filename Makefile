# Every target installs what it needs when it is missing, and only then:
# Debian packages (apt), a virtual environment in .venv, and the package
# itself (editable, C++ core built by scikit-build-core into build/py).

PYTHON     ?= python3
VENV       := .venv
VPY        := $(VENV)/bin/python
BUILD_DIR  := build/py
OUT        ?= out
APT_PACKAGES := g++ make cmake pkg-config libeigen3-dev libfcl-dev libccd-dev \
                liborocos-kdl-dev liburdfdom-dev libompl-dev libboost-dev libgtest-dev \
                libboost-serialization-dev libboost-filesystem-dev libboost-system-dev \
                libnanoflann-dev chromium
# chromium: the tests load the viewer's saved page in headless Chromium.
SUDO       := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
CORE_SOURCES := $(shell find cpp -type f) CMakeLists.txt pyproject.toml

.PHONY: all demo test test-cpp test-python bench clean distclean deps

all: .stamp-install

deps: .stamp-apt

.stamp-apt: Makefile
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q $$missing; \
	fi
	@touch $@

.stamp-venv:
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --upgrade pip
	$(VPY) -m pip install -q "scikit-build-core>=0.10" "pybind11>=2.12" "numpy>=1.24"
	@touch $@

# Non-isolated so that the build reuses build/py incrementally and never
# fetches a PyPI cmake; the C++ unit tests are built in the same tree.
.stamp-install: .stamp-apt .stamp-venv $(CORE_SOURCES)
	$(VPY) -m pip install -q --no-build-isolation -e ".[test,bench]" \
	  -C build-dir=$(BUILD_DIR) -C cmake.define.TETHERPLAN_BUILD_TESTS=ON
	@touch $@

demo: .stamp-install
	$(VENV)/bin/tetherplan demo --out $(OUT)/demo

test: test-cpp test-python

test-cpp: .stamp-install
	ctest --test-dir $(BUILD_DIR) --output-on-failure

# Both cores (or all a machine has); workers steal queued tests from each
# other, and share planned results through tests/conftest.py's plan cache.
test-python: .stamp-install
	$(VPY) -m pytest -q -n auto --dist worksteal tests

bench: .stamp-install
	$(VPY) benchmarks/kinematics.py --out $(OUT)/bench
	$(VPY) benchmarks/collision.py --out $(OUT)/bench
	$(VPY) benchmarks/planners.py --out $(OUT)/bench
	$(VPY) benchmarks/random_tasks.py --out $(OUT)/bench
	$(VPY) benchmarks/sim.py --out $(OUT)/bench
	$(VPY) benchmarks/scale.py --out $(OUT)/bench

clean:
	rm -rf build $(OUT) .stamp-install
	find . -name __pycache__ -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV) .stamp-venv .stamp-apt
