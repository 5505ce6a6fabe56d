# The two commands of the README: `make reproduce` (the main job) and `make test`.
# Both set everything up from nothing: a virtual environment in .venv with the project
# installed (editable) with its test extra. Only Python >= 3.11 with pip and venv is
# assumed; set PYTHON=... to choose the interpreter.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
# one sanitize file, used identically here and in CI
NBVAL  := --nbval --nbval-current-env --nbval-sanitize-with .ci/nbval-sanitize.cfg
# notebooks use the kernel's inline backend, whatever the calling shell sets
unexport MPLBACKEND

.PHONY: help install test lint fe-check unit reproduce lab bench student clean

help:
	@echo "make reproduce  execute every notebook, write figures/ and REPORT.md"
	@echo "make test       lint, unit tests and nbval over notebooks/"
	@echo "make lab        open a working copy of the notebooks in JupyterLab (build/lab/)"
	@echo "make bench      run the benchmarks (benchmarks/)"
	@echo "make student    write the student edition of the notebooks to build/student/"

# the virtual environment itself (Python >= 3.11, an up-to-date pip)
$(VENV)/.ready:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "vbi needs Python >= 3.11; set PYTHON=python3.11 or newer")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	touch $@

$(STAMP): pyproject.toml $(VENV)/.ready
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# make lab needs only the notebooks extra (JupyterLab, the kernel, numba), not the test one
LAB_STAMP := $(VENV)/.installed-notebooks
$(LAB_STAMP): pyproject.toml $(VENV)/.ready
	$(BIN)/python -m pip install --quiet -e '.[notebooks]'
	touch $(LAB_STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check vbi tests benchmarks

# The FE notebook needs OpenSeesPy, whose shared library needs the system BLAS/LAPACK
# runtime. As root on a Debian-like machine (CI) it is installed; otherwise we say what to do.
FE_IMPORT := $(BIN)/python -c "import openseespy.opensees" >/dev/null 2>&1
fe-check: $(STAMP)
	@$(FE_IMPORT) || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "make: installing libblas3 liblapack3 (the BLAS/LAPACK runtime of OpenSeesPy)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	      libblas3 liblapack3 >/dev/null; \
	  fi; \
	  $(FE_IMPORT) || { \
	    echo "make: openseespy cannot load: it needs the BLAS/LAPACK runtime."; \
	    echo "      On Debian/Ubuntu: apt-get install libblas3 liblapack3"; \
	    exit 1; }; }

test: lint fe-check
	$(BIN)/python -m pytest $(NBVAL) tests notebooks

unit: $(STAMP)
	$(BIN)/python -m pytest tests

reproduce: $(STAMP) fe-check
	$(BIN)/python -m vbi reproduce

# JupyterLab on a working copy, build/lab/notebooks: the committed notebooks are nbval's
# reference and are never rewritten by autosave; a notebook already copied is kept (your
# work stays) -- delete it from build/lab/notebooks to start again from the committed one.
lab: $(LAB_STAMP)
	mkdir -p build/lab/notebooks
	@for f in notebooks/*.ipynb; do t=build/lab/notebooks/$$(basename $$f); \
	  test -e $$t || cp $$f $$t; done
	ln -sfn ../../docs build/lab/docs
	$(BIN)/jupyter lab build/lab/notebooks

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

# the notebooks with every solution replaced by a stub (nbgrader's ClearSolutions)
student: $(STAMP)
	$(BIN)/python -m vbi student --notebooks notebooks --out build/student

clean:
	rm -rf build figures REPORT.md .pytest_cache
