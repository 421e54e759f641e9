# The two commands of a fresh machine: `make run` (the S1000 case study) and `make test`.
# Both install what is missing (scripts/bootstrap), configure and build.
.PHONY: all bootstrap build run test unit fuzz-smoke fuzz bench format format-check clean

JOBS ?= 2
# ccache: share hits between build folders and between clones in other folders (CI).
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1
FUZZ_SECONDS ?= 10
HAVEN := build/release/bin/haven
S1000 := examples/s1000

all: build

bootstrap:
	@scripts/bootstrap

build/release/build.ninja: | bootstrap
	@cmake --preset release >/dev/null

build: bootstrap build/release/build.ninja
	@cmake --build --preset release -j $(JOBS)

run: build
	@scripts/run-case-study $(HAVEN)

build/dev/build.ninja: | bootstrap
	@cmake --preset dev >/dev/null

unit: bootstrap build/dev/build.ninja
	@cmake --build --preset dev -j $(JOBS)
	@ctest --preset dev

build/fuzz/build.ninja: | bootstrap
	@cmake --preset fuzz >/dev/null

fuzz-smoke: bootstrap build/fuzz/build.ninja
	@cmake --build --preset fuzz -j $(JOBS) --target fuzz_all
	@scripts/fuzz $(FUZZ_SECONDS)

test: unit fuzz-smoke

fuzz: bootstrap build/fuzz/build.ninja
	@cmake --build --preset fuzz -j $(JOBS) --target fuzz_all
	@scripts/fuzz $${FUZZ_SECONDS:-300}

bench: build
	@scripts/bench

format:
	@clang-format-19 -i $$(git ls-files '*.cpp' '*.hpp')

format-check:
	@clang-format-19 --dry-run -Werror $$(git ls-files '*.cpp' '*.hpp')

clean:
	@rm -rf build
