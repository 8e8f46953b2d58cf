# Thin wrapper over CMake. `make demo` and `make test` work on a fresh
# Debian 12 machine as root: they install missing build dependencies first.
BUILD_DIR ?= build
ASAN_DIR ?= build-asan
JOBS ?= 2
CMAKE_FLAGS ?= -DCMAKE_BUILD_TYPE=RelWithDebInfo
# `make bench` builds its own tree: the shipped build's flags, asserts off.
BENCH_DIR ?= build-release
BENCH_FLAGS ?= -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMF_ASSERTS=OFF -DMF_TESTS=OFF
FUZZ_DIR ?= build-fuzzers
FUZZ_SECONDS ?= 60
FUZZ_JOBS ?= 1
PREFIX ?= /usr/local

.PHONY: all deps build test demo sanitize fuzz valgrind bench bench-build mutate install clean

all: build

deps:
	@sh scripts/install-deps.sh

build: deps
	@cmake -S . -B $(BUILD_DIR) $(CMAKE_FLAGS) >/dev/null
	@cmake --build $(BUILD_DIR) -j $(JOBS)

# Every test (asserts on, see MF_ASSERTS), then the names and count of the skipped ones.
test: build
	@cd $(BUILD_DIR) && status=0 && ctest --output-on-failure -j $(JOBS) || status=$$?; \
	    sh $(CURDIR)/scripts/skipped-tests.sh .; exit $$status

# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer.
sanitize: deps
	@cmake -S . -B $(ASAN_DIR) -DCMAKE_BUILD_TYPE=Debug -DMF_SANITIZE=ON -DMF_BENCH=OFF >/dev/null
	@cmake --build $(ASAN_DIR) -j $(JOBS)
	@cd $(ASAN_DIR) && status=0 && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	    ctest --output-on-failure -j $(JOBS) || status=$$?; sh $(CURDIR)/scripts/skipped-tests.sh .; exit $$status

# Every libFuzzer target (fuzz/fuzz_*.c, clang with ASan+UBSan) for FUZZ_SECONDS
# each, seeded from tests/corpus/; FUZZ_JOBS of them at a time.
fuzz: deps
	@MF_EXTRA_PACKAGES="clang libclang-rt-14-dev libomp-dev" sh scripts/install-deps.sh
	@FUZZ_JOBS=$(FUZZ_JOBS) JOBS=$(JOBS) bash scripts/fuzz.sh $(FUZZ_DIR) $(FUZZ_SECONDS)

# A quick set of command lines under valgrind memcheck: no errors, no definite or indirect leaks.
valgrind: build
	@MF_EXTRA_PACKAGES="valgrind" sh scripts/install-deps.sh
	@bash scripts/valgrind-cli.sh $(BUILD_DIR)

demo: build
	@sh scripts/demo.sh $(BUILD_DIR)/midframe

bench-build: deps
	@cmake -S . -B $(BENCH_DIR) $(BENCH_FLAGS) >/dev/null
	@cmake --build $(BENCH_DIR) -j $(JOBS)

bench: bench-build
	@sh bench/run.sh $(BENCH_DIR)

# Mutation testing (a developer tool, slow; not part of CI): each one-line bug of
# scripts/mutations.txt in a scratch copy of the tree, against the test suite.
mutate: deps
	@nice bash scripts/mutate.sh

# Headers, both libraries (static and shared), the program and the pkg-config files
# under PREFIX (default /usr/local), staged below DESTDIR when it is set.
install: build
	@DESTDIR="$(DESTDIR)" cmake --install $(BUILD_DIR) --prefix "$(PREFIX)"

clean:
	rm -rf $(BUILD_DIR) $(ASAN_DIR) $(FUZZ_DIR) $(BENCH_DIR)
