#!/usr/bin/env bash
# Installs what is missing (deploy/install-deps.sh --tests: the run set and the test set), builds
# every target, and runs every test with ctest: unit and integration tests
# (labels unit, integration) in build/, then a short run of each libFuzzer target (label fuzz,
# about 10 s each) in build-fuzz/, a clang build with the fuzzer and sanitizers.
set -euo pipefail
if [ "${1:-}" = --help ] || [ "${1:-}" = -h ]; then
  echo "usage: deploy/test.sh [CTEST OPTIONS...]   e.g. -L unit, -R integration_faults"
  echo "Installs what is missing, builds, runs every test (ctest), then the fuzz targets."
  exit 0
fi
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
jobs=$(nproc)
"$root/deploy/install-deps.sh" --tests

# -DUAV_TESTS=ON: a build/ that deploy/run.sh configured has the programs only.
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUAV_TESTS=ON
cmake --build "$root/build" -- -j"$jobs"
(cd "$root/build" && ctest --output-on-failure -j"$jobs" --timeout 600 "$@")

# The example role of tests/example_role (a role is its folder and one line) in a tree of its own:
# the programs its test runs, every role's executable among them (uav_scenario roles).
example="$root/build-example"
cmake -S "$root" -B "$example" -G Ninja -DCMAKE_BUILD_TYPE=Release -DUAV_EXAMPLE_ROLE=ON >/dev/null
cmake --build "$example" --target uav_scenario -- -j"$jobs"
mapfile -t example_targets < <("$example/bin/uav_scenario" roles | cut -f6 | tr ' ' '\n')
cmake --build "$example" --target "${example_targets[@]}" uav_composed uav_viewer uav_mcap_info \
  -- -j"$jobs"
(cd "$example" && ctest --output-on-failure --timeout 600 -R integration_example_role)

cmake -S "$root" -B "$root/build-fuzz" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_COMPILER=clang++ -DUAV_FUZZ=ON >/dev/null
cmake --build "$root/build-fuzz" --target fuzz_scenario fuzz_idl fuzz_viewer -- -j"$jobs"
(cd "$root/build-fuzz" && ctest --output-on-failure -j"$jobs" -L fuzz)
