#!/usr/bin/env bash
# The coverage table of docs/regress.md ("Coverage"): per model term of the reduced set, the
# smallest relative change `clothcmp regress tests/regression` catches against the stored
# baselines, and what fails first. The terms and how each is scaled are
# tests/regress_terms.h's, the ones tests/regress_coverage.cpp holds to 1 %.
#   scripts/regress_sensitivity.sh        # prints a Markdown table
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --build build --target clothcmp regress_sensitivity >&2
echo "<!-- scripts/regress_sensitivity.sh, $(date -u +%Y-%m-%d), $(git rev-parse --short HEAD) -->"
./build/tests/regress_sensitivity ./build/clothcmp
