#!/usr/bin/env bash
# Fuzz car-file parsing for a bounded time (default 60 s): ./scripts/fuzz.sh [SECONDS]
# Needs a nightly toolchain (rustup toolchain install nightly) and cargo-fuzz (installed if missing).
set -euo pipefail
cd "$(dirname "$0")/.."
secs="${1:-60}"
command -v cargo-fuzz >/dev/null 2>&1 || cargo install cargo-fuzz --locked
mkdir -p fuzz/corpus/car_file
cp cars/*.toml fuzz/corpus/car_file/ 2>/dev/null || true
cd fuzz
cargo +nightly fuzz run car_file corpus/car_file -- -max_total_time="$secs" -max_len=65536
