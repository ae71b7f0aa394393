# Every target sets itself up: a fresh clone needs only Python 3.11 and gcc.
PYTHON ?= python3.11
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCH_STAMP := $(VENV)/.bench-installed

.PHONY: setup setup-targets test analyse demo docs-tables sweep bench bench-sweep bench-agreement generated clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found; set PYTHON=/path/to/python3.11" >&2; exit 2; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test]"
	@touch $(STAMP)

setup: $(STAMP)

# the ARM targets' cross compilers and emulators from Debian's packages (apt-get, as root or with sudo)
setup-targets:
	tools/install-targets

# two pytest-xdist workers, each test file on one of them (its module fixtures built once); the
# compiled objects, libraries and generated code the files share are built once per session
# (tests/conftest.py: made_once; $VDCGEN_CACHE/build): TEST_WORKERS=0 runs the suite in one process
TEST_WORKERS ?= 2

test: $(STAMP)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile

# cppcheck (MISRA C 2012 addon) and gcc -fanalyzer over the C vdcgen writes by hand, every shipped
# spec in double and float with its FMU's wrapper, the M4F start-up and the closed loop
# (vdcgen/emit/lint.py; the deviations with their reasons: vdcgen/emit/deviations.toml; docs/c-api.md)
analyse: $(STAMP)
	$(PY) -m vdcgen.emit.lint --out build/analyse

generated: $(STAMP)
	$(VENV)/bin/vdcgen compile specs/hydraulic_2dof.yaml
	$(VENV)/bin/vdcgen compile specs/serial_6dof.yaml
	$(VENV)/bin/vdcgen compile specs/crane_3dof.yaml
	$(VENV)/bin/vdcgen compile specs/panda.yaml
	$(VENV)/bin/vdcgen compile specs/timber_crane_4dof.yaml

demo: $(STAMP)
	$(VENV)/bin/vdcgen validate specs/hydraulic_2dof.yaml
	$(VENV)/bin/vdcgen compile specs/hydraulic_2dof.yaml -o build/demo/hydraulic_2dof
	$(VENV)/bin/vdcgen check specs/hydraulic_2dof.yaml --report report/check.md > /dev/null
	$(VENV)/bin/vdcgen demo --out report
	@echo "report: report/README.md (every shipped spec: the rig, the crane, the 6-DOF arm, the Panda)"

# docs/simulation.md's quoted tables rewritten from the demo's output (tests/docs/test_quoted_numbers.py compares them)
docs-tables: demo
	$(VENV)/bin/python -m vdcgen.sim.tables docs/simulation.md report

# the design studies of docs/sweep.md (vdcgen sweep on a local dask cluster, one worker per core)
sweep: $(STAMP)
	$(VENV)/bin/vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/stiffness-filter.yaml --out report/sweeps/stiffness-filter
	$(VENV)/bin/vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/robustness.yaml --out report/sweeps/robustness
	$(VENV)/bin/vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/paper-law.yaml --out report/sweeps/paper-law
	$(VENV)/bin/vdcgen sweep specs/hydraulic_2dof.yaml specs/sweeps/paper-flow.yaml --out report/sweeps/paper-flow
	@echo "studies: report/sweeps/{stiffness-filter,robustness,paper-law,paper-flow}/report.md"

# the bench extra: cmeel-eigen, Eigen's headers for the C++ side-by-side benchmark (bench/cpp.py), and
# mujoco for the MuJoCo baseline (bench/mujoco_baseline.py); installed again when pyproject.toml changes (through $(STAMP))
$(BENCH_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e ".[test,bench]"
	@touch $(BENCH_STAMP)

bench: $(BENCH_STAMP)
	$(PY) -m bench

bench-sweep: $(STAMP)
	$(PY) -m bench.sweep

# issue 22: check --scenario against simulate over every shipped spec, scenario and variant (long)
bench-agreement: $(STAMP)
	$(PY) -m bench.agreement

clean:
	rm -rf build .pytest_cache
