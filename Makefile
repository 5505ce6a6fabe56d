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

.PHONY: help install test test-fast lint fe-check browser-check unit reproduce lab app book \
        bench student student-book clean

help:
	@echo "make reproduce  execute every notebook, write figures/ and REPORT.md"
	@echo "make test       lint, unit tests, nbval over notebooks/, browser tests"
	@echo "make test-fast  the same without the browser tests"
	@echo "make lab        open a working copy of the notebooks in JupyterLab (build/lab/)"
	@echo "make app        serve the widget notebooks as apps (Voila) on http://localhost:8866"
	@echo "make book       render the executed notebooks as a static HTML book (build/book/)"
	@echo "make bench      run the benchmarks (benchmarks/)"
	@echo "make student    write the student edition (notebooks, and the package without"
	@echo "                the answer key) to build/student/"
	@echo "make student-book  the students' HTML book (build/student-book/, no answers)"

# the virtual environment itself (Python >= 3.11, an up-to-date pip)
$(VENV)/.ready:
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "vbi needs Python >= 3.11; set PYTHON=python3.11 or newer")'
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	touch $@

$(STAMP): pyproject.toml $(VENV)/.ready
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# make lab needs only the notebooks extra (JupyterLab, the kernel), not the test one
LAB_STAMP := $(VENV)/.installed-notebooks
$(LAB_STAMP): pyproject.toml $(VENV)/.ready
	$(BIN)/python -m pip install --quiet -e '.[notebooks]'
	touch $(LAB_STAMP)

install: $(STAMP)

lint: $(STAMP)
	$(BIN)/ruff check vbi tests benchmarks docs/book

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

# The browser tests (tests/test_browser.py) drive Debian's headless Chromium through its
# ChromeDriver. As root on a Debian-like machine (CI) both are installed; otherwise the
# tests are skipped and say why.
BROWSER_OK := command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1
browser-check:
	@$(BROWSER_OK) || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "make: installing chromium chromium-driver (for the browser tests)"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	      chromium chromium-driver >/dev/null; \
	  fi; \
	  $(BROWSER_OK) || echo "make: no chromium/chromedriver: the browser tests will be skipped" \
	    "(on Debian/Ubuntu: apt-get install chromium chromium-driver)"; }

# on every core (pytest-xdist); conftest.py keeps a notebook's cells, and the tests that
# share a server, on one worker
XDIST := -n auto --dist loadgroup

test: lint fe-check browser-check
	$(BIN)/python -m pytest $(XDIST) $(NBVAL) tests notebooks

# everything but the browser (JupyterLab, Voila, book, Binder venv) tests and the slow
# check (the FE exercise's check)
test-fast: lint fe-check
	$(BIN)/python -m pytest $(XDIST) $(NBVAL) -m "not browser and not binder and not slow" \
	  tests notebooks

unit: $(STAMP)
	$(BIN)/python -m pytest tests

reproduce: $(STAMP) fe-check
	$(BIN)/python -m vbi reproduce

# JupyterLab on a working copy, build/lab/notebooks: the committed notebooks are nbval's
# reference and are never rewritten by autosave; a notebook already copied is kept (your
# work stays) -- delete it from build/lab/notebooks to start again from the committed one.
# Jupyter Server stops as root ("Running as root is not recommended"): as root (a container,
# CI) LAB_ARGS is --allow-root; set LAB_ARGS=... for other options.
LAB_ARGS ?= $(shell [ "$$(id -u)" = 0 ] && echo --allow-root)
lab: $(LAB_STAMP)
	mkdir -p build/lab/notebooks
	@for f in notebooks/*.ipynb; do t=build/lab/notebooks/$$(basename $$f); \
	  test -e $$t || cp $$f $$t; done
	ln -sfn ../../docs build/lab/docs
	$(BIN)/jupyter lab $(LAB_ARGS) build/lab/notebooks

# Voila serves the notebooks as apps (code hidden, widgets live), on 127.0.0.1 without a
# token. For a classroom on one machine, with a word the students type once:
#   make app VOILA_ARGS="--Voila.ip=0.0.0.0 --port=8866 --token=<word>"
# and give students http://<this machine>:8866/?token=<word>. notebooks/voila.json (read
# because Voila runs in notebooks/) holds the server's settings: the extensions Voila skips,
# at most 40 kernels (vbi/teach/server.py; a page beyond them is HTTP 503) and the culling
# of a kernel no page is connected to after 120 s idle. VOILA_ARGS overrides any of them,
# e.g. --CappedKernelManager.max_kernels=60. Voila, unlike JupyterLab, runs as root as is.
APP_STAMP := $(VENV)/.installed-app
VOILA_ARGS ?= --port=8866
$(APP_STAMP): pyproject.toml $(VENV)/.ready
	$(BIN)/python -m pip install --quiet -e '.[app]'
	touch $(APP_STAMP)

app: $(APP_STAMP)
	cd notebooks && ../$(BIN)/voila --no-browser $(VOILA_ARGS) .

# The static HTML book (the instructor's: it shows the solutions): Sphinx + MyST-NB render
# the notebooks as executed and stored (by make reproduce or by hand), without running them
# again, with 00_start_here as the front page and docs/MODEL.md and docs/instructor.md as
# pages. Offline: no CDN is needed. The students' book is make student-book.
BOOK_STAMP := $(VENV)/.installed-book
$(BOOK_STAMP): pyproject.toml $(VENV)/.ready
	$(BIN)/python -m pip install --quiet -e '.[book]'
	touch $(BOOK_STAMP)

book: $(BOOK_STAMP)
	rm -rf build/book-src && mkdir -p build/book-src/notebooks build/book-src/docs
	@if [ -n "$$(ls build/notebooks/*.ipynb 2>/dev/null)" ] && \
	    [ "$$(ls build/notebooks/*.ipynb | wc -l)" = "$$(ls notebooks/*.ipynb | wc -l)" ]; then \
	  echo "make: the book renders build/notebooks/ (executed by make reproduce)"; \
	  cp build/notebooks/*.ipynb build/book-src/notebooks/; \
	else \
	  echo "make: no complete build/notebooks/ (make reproduce): the book renders the" \
	    "committed notebooks with their stored outputs"; \
	  cp notebooks/*.ipynb build/book-src/notebooks/; fi
	cp docs/MODEL.md docs/instructor.md docs/troubleshooting.md docs/references.md build/book-src/docs/
	$(BIN)/python -m sphinx -q -b html -W --keep-going -c docs/book build/book-src build/book
	@echo "make: the book is in build/book/ (open build/book/index.html)"

# The students' book: the student edition (make student) with MODEL.md and the
# troubleshooting page, without the instructor's guide (it has the answers)
student-book: student $(BOOK_STAMP)
	rm -rf build/student-book-src && mkdir -p build/student-book-src/notebooks
	cp build/student/*.ipynb build/student-book-src/notebooks/
	mkdir -p build/student-book-src/notebooks/docs
	cp build/student/docs/*.md build/student-book-src/notebooks/docs/
	$(BIN)/python -m sphinx -q -b html -W --keep-going -c docs/book build/student-book-src build/student-book
	@echo "make: the students' book is in build/student-book/ (open build/student-book/index.html)"

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

# the notebooks with every solution replaced by a stub (nbgrader's ClearSolutions)
student: $(STAMP)
	$(BIN)/python -m vbi student --notebooks notebooks --out build/student --wheel

clean:
	rm -rf build figures REPORT.md .pytest_cache
