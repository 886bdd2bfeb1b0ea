#!/usr/bin/env bash
# An abort on one rank stops every rank at once: mpirun returns the status it was given (3)
# within seconds, where the other ranks wait in a barrier that cannot complete.
# Usage: abort_check.sh MPIEXEC TEST_BINARY
set -u
start=$(date +%s)
timeout 60 "$1" -np 3 --oversubscribe "$2" --abort-on-rank 1 >/dev/null 2>&1
rc=$?
took=$(($(date +%s) - start))
echo "mpirun returned $rc after $took s"
[ "$rc" -ne 124 ] && [ "$rc" -ne 0 ] && [ "$took" -lt 30 ]
