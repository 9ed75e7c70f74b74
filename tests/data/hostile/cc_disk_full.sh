#!/bin/sh
# Hostile input of issue 17 part 3 (tests/data/hostile/README.md): a C compiler whose output
# disk is full. Used as CC=<this file>; it fails as gcc does then.
echo "cc1: fatal error: closing output file: No space left on device" >&2
echo "compilation terminated." >&2
exit 1
