# navstrat: set-up, run, test, bench. Every target sets up what it needs,
# idempotently: a second `make setup` only checks and returns.
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
STAMPS := $(ROOT)/.stamps
WS := $(ROOT)/catkin_ws
ROS := source $(WS)/devel/setup.bash
PKG_SOURCES := $(shell find $(WS)/src -maxdepth 3 \( -name package.xml -o -name CMakeLists.txt -o -name setup.py -o -name '*.msg' -o -name '*.srv' -o -path '*/scripts/*' -o -name '*.sh.em' \) 2>/dev/null)

.PHONY: setup run test bench bench-graph bench-batch-identity bench-soak study wheel clean
setup: $(STAMPS)/build

$(STAMPS)/apt: $(ROOT)/debian-packages.txt
	@mkdir -p $(STAMPS)
	@bash $(ROOT)/tools/install_debian_packages.sh $(ROOT)/debian-packages.txt
	@touch $@

$(STAMPS)/venv: $(ROOT)/requirements.txt $(STAMPS)/apt
	@test -x $(PY) || /usr/bin/python3 -m venv --system-site-packages $(VENV)
	@echo "installing PyPI packages into .venv"
	@$(PY) -m pip install --disable-pip-version-check -q -r $(ROOT)/requirements.txt > $(STAMPS)/pip.log 2>&1 \
	  || { grep -v 'WARNING: Location' $(STAMPS)/pip.log | tail -20; echo "pip install failed (log: $(STAMPS)/pip.log)"; exit 1; }
	@# The cores are importable from the venv without sourcing ROS (analyze_bag, experiment).
	@site=$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])'); \
	  printf '%s\n' $(WS)/src/navstrat_sim/src $(WS)/src/navigation_strategies/src > $$site/navstrat.pth
	@touch $@

$(STAMPS)/build: $(STAMPS)/venv $(PKG_SOURCES)
	@cd $(WS) && /usr/bin/env -u PYTHONPATH catkin_make -DPYTHON_EXECUTABLE=$(PY) -DCATKIN_ENABLE_TESTING=OFF > $(STAMPS)/catkin_make.log 2>&1 \
	  || { tail -40 $(STAMPS)/catkin_make.log; echo "catkin_make failed (full log: $(STAMPS)/catkin_make.log)"; exit 1; }
	@echo "workspace built: source catkin_ws/devel/setup.bash"
	@touch $@

# The README's main job: a 50-trial Q-learning run, outputs in results/. Exits non-zero when the run was refused at
# start: by the launch check (roslaunch then exits non-zero) or by the gating node, which says so in the file
# NAVSTRAT_RUN_STATUS names (roslaunch itself exits 0 whatever its nodes did).
run: setup
	@$(ROS) && status=$$(mktemp) && rc=0 && { NAVSTRAT_RUN_STATUS=$$status roslaunch navigation_strategies qlearning.launch $(ARGS) || rc=$$?; } \
	  && code=$$(cat $$status) && rm -f $$status && exit $$(( rc ? rc : $${code:-1} ))

# The README's test command (also what .ci/run calls). Two pytest-xdist workers, one test file at a time each (a
# file's module and session fixtures, e.g. the wheel's venv, are built once, in one worker), handed out in the
# collection's order, the costliest files first (tests/conftest.py; xdist would otherwise reorder them by their number
# of tests); PYTEST_ARGS come after, so `make test PYTEST_ARGS='-n 0 tests/...'` runs one file in this process.
PYTEST_WORKERS := -n 2 --dist loadfile --no-loadscope-reorder
test: setup
	@$(ROS) && cd $(ROOT) && $(PY) -m pytest $(PYTEST_WORKERS) $(PYTEST_ARGS)

# The quick benchmarks (a few minutes): simulator step, headless runner (in-process with and without the scan skip,
# and the whole experiment process), bag analysis, worlds, local pool vs Dask, Gymnasium envs, the pip install (wheel,
# a venv without ROS, the notebook), runs in batches and the vector envs.
BENCH_QUICK := bench/bench_sim.py bench/bench_headless.py bench/bench_bag_analysis.py bench/bench_world.py bench/bench_dask.py bench/bench_envs.py \
  bench/bench_pip.py bench/bench_batch.py
# The ROS graph at real-time factors 1 / 10 / 20, the CPU of each of its processes, against the headless model, and
# byte-identical to the headless lockstep runner over 20 seeds x 10 trials (tens of minutes).
BENCH_GRAPH := bench/bench_real_time_factor.py bench/bench_graph_cpu.py bench/bench_graph_vs_headless.py bench/bench_lockstep_identity.py
bench: setup
	@$(ROS) && cd $(ROOT) && for b in $(BENCH_QUICK); do echo "== $$b"; $(PY) $$b || exit 1; done

bench-graph: setup
	@$(ROS) && cd $(ROOT) && for b in $(BENCH_GRAPH); do echo "== $$b"; $(PY) $$b || exit 1; done

# Runs in batches against the same runs alone, 20 seeds x 10 trials per gating type and timing model, and every
# variant: byte-identical CSVs (tens of minutes).
bench-batch-identity: setup
	@$(ROS) && cd $(ROOT) && echo "== bench/bench_batch_identity.py" && $(PY) bench/bench_batch_identity.py $(ARGS)

# Soak: a 500-trial headless run and a 100-trial graph run at factor 20 (memory growth, factor drift; ~30 min).
bench-soak: setup
	@$(ROS) && cd $(ROOT) && echo "== bench/bench_soak.py" && $(PY) bench/bench_soak.py $(ARGS)

# The tutorial's whole analysis, headless, into study/REPORT.md and its PNGs (runs cached in
# results/study-cache: a second `make study` only rewrites the report; ARGS e.g. --jobs 4).
study: setup
	@cd $(ROOT) && $(PY) -m navigation_strategies.experiments.study --out study --cache results/study-cache $(ARGS)

# The pip distribution (docs/python.md): dist/navstrat-<version>.tar.gz and the wheel built from it (no ROS needed).
wheel: $(STAMPS)/venv
	@cd $(ROOT) && rm -rf build dist && $(PY) -m build --no-isolation --outdir dist . > $(STAMPS)/wheel.log 2>&1 \
	  || { tail -20 $(STAMPS)/wheel.log; echo "building the wheel failed (log: $(STAMPS)/wheel.log)"; exit 1; }
	@ls $(ROOT)/dist

clean:
	rm -rf $(WS)/build $(WS)/devel $(STAMPS) $(ROOT)/build $(ROOT)/dist
