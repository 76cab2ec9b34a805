#!/usr/bin/env bash
# A longer fuzzing run than CI's 60 s: prints libFuzzer's executions, rate and corpus growth.
#
#   bench/fuzz_firmware.sh [seconds]     (default 600)
set -euo pipefail
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
exec "$repo/tools/fuzz" --seconds "${1:-600}"
