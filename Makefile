# Set-up and the two jobs of the README.  Everything installs from scratch
# into .venv (a plain, non-editable `pip install .`, as a user gets it).
VENV ?= .venv
PYTHON ?= python3
OUT ?= out
SOURCES := pyproject.toml $(shell find app cosim identify fmu_src modelDescription -type f -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: demo test clean

$(VENV)/.installed: $(SOURCES)
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip 'setuptools>=77'   # for --no-build-isolation reinstalls
	$(VENV)/bin/python -m pip install --quiet '.[test]'
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/vsensor demo --out $(OUT)

test: $(VENV)/.installed
	$(VENV)/bin/pytest -n 2

clean:
	rm -rf $(VENV) $(OUT) build *.egg-info
