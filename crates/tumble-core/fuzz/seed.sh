#!/bin/sh
# Make the seed corpus of each fuzz target from the built-in figures, terrains and tasks.
set -e
cd "$(dirname "$0")"
root=../../..
mkdir -p corpus/figure corpus/terrain corpus/task corpus/inputs
cp "$root"/figures/*.toml corpus/figure/
cp "$root"/terrains/*.toml corpus/terrain/
cp "$root"/tasks/*.toml corpus/task/
# inputs: the first byte picks the task (even: flip, continuous; odd: luxo, discrete)
printf '\000[{"targets": [0.5]}, {"targets": [-1.25]}, {"targets": [2.0]}]' > corpus/inputs/flip.json
printf '\001[{"primitive": 0}, {"primitive": 4}, {"primitive": 2}]' > corpus/inputs/luxo.json
printf '\000[]' > corpus/inputs/empty.json
