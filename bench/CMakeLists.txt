# benchmarks (JSON output); filled by the issues that measure things
