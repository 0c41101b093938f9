#!/usr/bin/env bash
# Builds every fuzz target as `cargo fuzz build -O` does (libFuzzer's coverage instrumentation,
# AddressSanitizer, debug assertions and overflow checks), without needing cargo-fuzz: the
# flags are cargo-fuzz's for a release build. Needs the nightly toolchain. The binaries land in
# fuzz/target/x86_64-unknown-linux-gnu/release/, where run.sh looks for them. On a 2-core
# machine the first build takes about an hour, a rebuild after a change to bravais about 25
# minutes.
set -euo pipefail
cd "$(dirname "$0")"
export RUSTFLAGS="-Cpasses=sancov-module -Cllvm-args=-sanitizer-coverage-level=4 \
-Cllvm-args=-sanitizer-coverage-inline-8bit-counters -Cllvm-args=-sanitizer-coverage-pc-table \
-Cllvm-args=-sanitizer-coverage-trace-compares --cfg fuzzing -Zsanitizer=address \
-Cdebug-assertions -Coverflow-checks -Ctarget-cpu=x86-64-v3"
cargo +nightly build --release --target x86_64-unknown-linux-gnu --bins "$@"
