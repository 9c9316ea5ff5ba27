"""Speed benchmarks (``make bench``): ratios against baselines run in the same process."""
