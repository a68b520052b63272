#!/usr/bin/env bash
# The fuzz targets for an hour in all (12 minutes each); see scripts/fuzz.sh.
set -euo pipefail
exec bash "$(dirname "$0")/fuzz.sh" 720
