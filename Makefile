# Two commands: `make run` (the service) and `make test` (the whole suite).
# Both create .venv and install the project into it when needed.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: run test bench campaign venv clean

$(STAMP): pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,cluster]'
	@touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(PY) -m server

test: $(STAMP)
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) -m bench

# The full robustness campaign of docs/ROBUSTNESS.md: 200 rides of 60 s per profile, all cores.
CAMPAIGN_OUT ?= campaign-out
campaign: $(STAMP)
	$(PY) -m twin.campaign.cli run --rides 200 --seconds 60 --out $(CAMPAIGN_OUT)

clean:
	rm -rf $(VENV) build *.egg-info test-artifacts
