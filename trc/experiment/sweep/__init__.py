"""Many runs: where they execute, their records (so a sweep resumes), where their run directories
go and what they are named; the benchmark over a suite and the reproduction table over seeds.
"""
