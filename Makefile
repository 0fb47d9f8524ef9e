# Two commands for a fresh Debian machine with Python 3.11, as root:
#   make run   -> set up and open the dashboard on the bundled sample scenario
#   make test  -> set up and run the whole test suite
# Serving the dashboard to a team (sign-in, roles, audit): make serve, see the README.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-$(shell cksum requirements.txt | cut -d' ' -f1)
# the project installed editable (the `mineplan` command, importable from any folder, as
# Dask workers need it); named after this checkout, so a venv shared by two checkouts
# is pointed at the one that runs make
EDITABLE := $(VENV)/.editable-$(shell echo '$(CURDIR)' | cksum | cut -d' ' -f1)
PORT   ?= 8501
ADDRESS ?= 0.0.0.0

.PHONY: run serve test fuzz lint bench bench-sweep bench-replay screenshots system-deps clean

# Debian's chromium (browser tests, kaleido image export), venv support, PostgreSQL
# (store tests) and nginx (the reverse-proxy example in deploy/, tests/browser/test_proxy.py).
system-deps:
	@python3 -c "import venv, ensurepip" 2>/dev/null || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv)
	@command -v chromium >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium)
	@ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql)
	@command -v nginx >/dev/null 2>&1 || test -x /usr/sbin/nginx || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq nginx)

$(STAMP): requirements.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -r requirements.txt 2> $(VENV)/pip.log \
	  || (cat $(VENV)/pip.log; exit 1)
	rm -f $(VENV)/.installed-*
	touch $(STAMP)

# after the requirements (newer $(STAMP)) and when pyproject.toml changes; no network:
# the build uses the venv's own setuptools
$(EDITABLE): $(STAMP) pyproject.toml
	$(PY) -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e . \
	  2> $(VENV)/pip-editable.log || (cat $(VENV)/pip-editable.log; exit 1)
	rm -f $(VENV)/.editable-*
	touch $(EDITABLE)

# one local dispatcher, no sign-in: this computer only
run: system-deps $(EDITABLE)
	$(VENV)/bin/streamlit run app.py --server.address 127.0.0.1 --server.port $(PORT)

# served to a team on ADDRESS: sign-in from .streamlit/secrets.toml, roles, audit trail
serve: system-deps $(EDITABLE)
	MINEPLAN_SERVE=1 $(VENV)/bin/streamlit run app.py --server.address $(ADDRESS) --server.port $(PORT)

lint: $(EDITABLE)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

test: system-deps $(EDITABLE)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m pytest

# Property tests with many more examples than `make test` (about ten minutes on 2 cores, plus
# the command-line properties: one real command an example, seconds each);
# FUZZ_EXAMPLES sets how many per property.
FUZZ_EXAMPLES ?= 1000
fuzz: system-deps $(EDITABLE)
	HYPOTHESIS_PROFILE=fuzz FUZZ_EXAMPLES=$(FUZZ_EXAMPLES) $(PY) -m pytest tests/pipeline/test_properties.py \
		tests/online/test_exact_execution.py \
		tests/pipeline/test_cli_properties.py

bench: $(EDITABLE)
	$(PY) bench/run.py

bench-sweep: $(EDITABLE)
	$(PY) bench/sweep.py

bench-replay: $(EDITABLE)
	$(PY) bench/replay.py

screenshots: system-deps $(EDITABLE)
	$(PY) -m tests.browser.screenshots docs/screenshots

clean:
	rm -rf $(VENV) .pytest_cache
