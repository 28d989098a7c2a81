# tumble: two commands on a fresh machine: `make demo` and `make test`.
#
# Everything Python goes into a virtual environment of the project's own, `.venv` at the root,
# made with `$(PYTHON) -m venv` and reused when present. So the same commands work with a
# system Python that refuses `pip install` (PEP 668, Debian and Ubuntu), with pyenv, and from
# inside another active venv. Afterwards run `.venv/bin/tumble`, or `source .venv/bin/activate`.
PYTHON ?= python3
VENV ?= .venv
VPY := $(VENV)/bin/python
VPIP := $(VPY) -m pip
# The package is rebuilt (a release build of the Rust core) only when its sources change.
SOURCES := pyproject.toml Cargo.toml Cargo.lock $(shell find crates python figures tasks terrains -type f \
	-not -path '*/target/*' -not -path '*/fuzz/*' -not -name '*.pyc' 2>/dev/null)
STAMP := $(VENV)/.tumble-installed
# The Cargo profile the core is built with for the venv: empty for the package's own (release,
# fat LTO: the fastest core, for demos and benchmarks). CI sets test-opt (the same code and the
# same IEEE results, without fat LTO and with parallel codegen), which builds in less than half
# the time; its package check still builds and runs the release wheel.
CORE_PROFILE ?=

.PHONY: demo test install venv test-rust test-python bench fuzz package-check clean

$(VPY):
	$(PYTHON) -m venv $(VENV)
	$(VPIP) install --quiet --upgrade pip

venv: $(VPY)

# Build the Rust core in release mode and install the package with its test extras.
$(STAMP): $(VPY) $(SOURCES)
	MATURIN_PEP517_ARGS="$(if $(CORE_PROFILE),--profile $(CORE_PROFILE))" $(VPIP) install --quiet '.[test]'
	touch $@

install: $(STAMP)

# The main job: plan a back-flip motion, verify it, and write it with its player, GIF and film strip.
demo: install
	$(VPY) -m tumble demo

# Every Rust and Python test.
test: test-rust test-python

test-rust:
	cargo test --profile test-opt --workspace --exclude tumble-py

test-python: install
	$(VPY) -m pytest -q

bench: install
	cargo bench -p tumble-core
	$(VPY) -m tumble bench

# A longer fuzz run by hand (nightly Rust and cargo-fuzz): FUZZ_SECONDS per loader.
FUZZ_SECONDS ?= 120
fuzz:
	cargo install --quiet cargo-fuzz
	cd crates/tumble-core/fuzz && ./seed.sh && for t in task figure terrain inputs; do \
		cargo +nightly fuzz run $$t -- -max_total_time=$(FUZZ_SECONDS) -rss_limit_mb=2048 -timeout=10 -max_len=16384; done

# The wheel (abi3, manylinux) and the sdist build, and the wheel alone runs the demo.
package-check:
	scripts/package-check $(PYTHON)

clean:
	cargo clean
	rm -rf build dist out $(VENV)
