# Benchmarks: their own executables (never timed tests). See README "Benchmarks".
