# tumble: two commands on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
PIP ?= $(PYTHON) -m pip

.PHONY: demo test install test-rust test-python bench clean

# Build the Rust core in release mode and install the package with its test extras.
install:
	$(PIP) install --quiet '.[test]'

# The main job: plan a back-flip motion, verify it, and write it with its player, GIF and film strip.
demo: install
	$(PYTHON) -m tumble demo

# Every Rust and Python test.
test: test-rust test-python

test-rust:
	cargo test --release --workspace --exclude tumble-py

test-python: install
	$(PYTHON) -m pytest -q

bench: install
	cargo bench -p tumble-core
	$(PYTHON) benches/bench_rollout.py

clean:
	cargo clean
	rm -rf build dist out
