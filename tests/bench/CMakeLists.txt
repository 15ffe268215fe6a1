# benchmarks (see run.sh)
