#!/usr/bin/env bash
# Installs what deepsig's build, tests and benchmarks need on Debian/Ubuntu, only if missing.
# The library itself needs nothing but a C++20 compiler; GoogleTest and Google Benchmark are
# for the tests and benchmarks, Eigen only for the GEMM comparison benchmark, clang and its
# runtime for the libFuzzer targets, chromium for the results page's browser test.
set -euo pipefail
want=(cmake g++ make libgtest-dev libbenchmark-dev libeigen3-dev chromium libfaiss-dev python3-numpy)
if [ "${1:-}" = "--fuzz" ]; then want+=(clang libclang-rt-dev); fi
missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi
