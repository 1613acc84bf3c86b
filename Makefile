# Two commands: `make run` (the service) and `make test` (the whole suite).
# Both create .venv and install the project into it when needed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test smoke bench campaign venv browser clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,cluster]'
	@touch $(STAMP)

venv: $(STAMP)

# ARGS go to the launcher, e.g. make run ARGS="--speed 2 --riderless"
run: $(STAMP)
	$(PY) -m server $(ARGS)

# Headless smoke tests: start a service on free ports, run koraidon-smoke against it, stop it.
smoke: $(STAMP)
	$(PY) -m server.smoke --start

# The browser tests drive Debian's chromium (no browser can be downloaded here): install it
# when it is absent and we are root, else say in one line what to run.
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "make: installing Debian's chromium for the browser tests"; \
	    DEBIAN_FRONTEND=noninteractive apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else \
	    echo "make test needs Debian's chromium for the browser tests: run 'sudo apt-get install chromium', then make test"; exit 1; \
	  fi; }

# Three passes: the simulation-only files (marker `sim`) on all cores, each file on one worker so
# its fixtures run once; the files with servers or a browser but no wall-clock rate (marker `io`)
# two at a time; then the tests with wall-clock rates, watchdogs and benchmarks one at a time, so
# that no ride beside them steals their 20 Hz or their watchdog's time. All three always run.
test: $(STAMP) browser
	@status=0; \
	$(PY) -m pytest -m sim -n auto --dist loadfile || status=1; \
	$(PY) -m pytest -m io -n 2 --dist loadfile || status=1; \
	$(PY) -m pytest -m "not sim and not io" || status=1; \
	exit $$status

bench: $(STAMP)
	$(PY) -m bench

# The full robustness campaign of docs/ROBUSTNESS.md: 200 rides of 60 s per profile, all cores.
# SEED 0 is the one tuned on, 1 the held-out one; CONTROLLER protected (default) or paper.
CAMPAIGN_OUT ?= campaign-out
SEED ?= 0
CONTROLLER ?= protected
campaign: $(STAMP)
	$(PY) -m twin.campaign.cli run --rides 200 --seconds 60 --seed $(SEED) --controller $(CONTROLLER) --out $(CAMPAIGN_OUT)

clean:
	rm -rf $(VENV) build *.egg-info test-artifacts
