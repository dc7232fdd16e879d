# fbpf — the PX4 convention: `make <target>` sets up, configures and builds as needed.
#   make demo     the main job (see README)
#   make test     the whole suite: release build and tests, ASan+UBSan unit tests, TSan thread tests,
#                 short libFuzzer runs of the parsers
#   make build    release build only          make bench    run every benchmark program
#   make debug    debug build                 make format   clang-format every source file
#   make tidy     clang-tidy (.clang-tidy) over every source of the release build; fails on findings
#   make package  the Debian package of the release build (cpack): build/release/fbpf_*.deb
#   make install  the release build installed (cmake --install): PREFIX (default the configured
#                 /usr/local; PREFIX=/usr puts the configuration in /etc), DESTDIR as usual
# Variables: JOBS (parallel build jobs, default nproc), TIDY_JOBS (clang-tidy processes, default 2).

JOBS ?= $(shell nproc)
TIDY_JOBS ?= 2
SETUP := scripts/setup.sh -q
FBPF := build/release/daemon/fbpf/fbpf

.PHONY: all setup build release debug asan tsan fuzz test test-release test-asan test-tsan test-fuzz demo bench \
        format format-check tidy clean install package

all: build

setup:
	@$(SETUP)

# One configure-and-build rule for every preset; `build` is the release one.
PRESETS := release debug asan tsan fuzz
build: release
$(PRESETS): setup
	@cmake --preset $@ >/dev/null
	@cmake --build --preset $@ -j $(JOBS)

# test-<preset>: that preset's build and its CTest suite.
SUITE_release := release suite
SUITE_asan := ASan+UBSan unit suite
SUITE_tsan := TSan thread suite
SUITE_fuzz := libFuzzer short runs
test-release test-asan test-tsan test-fuzz: test-%: %
	@echo "== $(SUITE_$*)"
	@ctest --preset $*

# Every suite runs even when an earlier one fails; the last line counts them all.
test: setup
	@scripts/test-suites.sh release asan tsan fuzz

# The paper's experiment on the default arena, every mode (fbpf experiment; see README), then the
# daemon flying the same mission live in `fbpf sim` (scripts/demo-live.sh).
demo: release
	@$(FBPF) field --synthetic --goal-deg 35 --lambda 0.1 --theta-cs-deg 10 -o out/demo/fig3.png
	@$(FBPF) experiment --arena config/arenas/paper.toml --trials 10 --out out/demo
	@echo "demo: figures in out/demo/ (top_view.png, inliers.png, top_<mode>.png), table in out/demo/summary.md"
	@scripts/demo-live.sh out/demo

install: release
	@cmake --install build/release $(if $(PREFIX),--prefix $(PREFIX))

package: release
	@cd build/release && cpack -G DEB

bench: release
	@for b in build/release/bench/bench_*; do echo "== $$b"; $$b || exit 1; done

format:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

format-check:
	@git ls-files '*.cpp' '*.hpp' | xargs clang-format --dry-run -Werror

# run-clang-tidy reads the release build's compile_commands.json (configuring is enough) and
# takes the checks and the header filter from .clang-tidy, where every warning is an error: any
# finding makes it exit non-zero.
tidy: setup
	@cmake --preset release >/dev/null
	@run-clang-tidy -p build/release -j $(TIDY_JOBS) -quiet

clean:
	rm -rf build
