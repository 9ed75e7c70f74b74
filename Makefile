# The two commands of the README. Each does its own set-up first.
PYTHON ?= python3
OUT ?= out

.PHONY: run test setup lint bench zoo

run: setup            ## generate the C, simulate Section 5, check C against Python, write figures and a summary
	annsym run --out $(OUT)

test: setup           ## the whole test suite (what CI runs)
	$(PYTHON) -m pytest -q -n 2 --dist loadfile

setup:
	@bash scripts/setup.sh

lint:
	ruff check . && ruff format --check .

bench: setup
	annsym bench

ZOO ?= zoo
zoo: setup            ## every arm of tests/arms.py through every command of the README; table in $(ZOO)/zoo.md
	$(PYTHON) -m tests.zoo.runner --out $(ZOO)
